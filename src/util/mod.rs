//! The bottom layer: helpers with no domain in them — one implementation of the transcendental
//! functions on every target ([`math`]), a seeded random number generator ([`rng`]), NumPy
//! `.npy` files ([`npy`]) and a line diff of two texts ([`diff`]).

pub mod diff;
pub mod math;
pub mod npy;
pub mod rng;
