//! The bottom layer: helpers with no domain in them — one implementation of the transcendental
//! functions on every target ([`math`]), a seeded random number generator ([`rng`]) and NumPy
//! `.npy` files ([`npy`]).

pub mod math;
pub mod npy;
pub mod rng;
