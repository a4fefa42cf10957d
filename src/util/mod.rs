//! The bottom layer: helpers with no domain in them — one implementation of the transcendental
//! functions on every target ([`math`]), a seeded random number generator ([`rng`]), NumPy
//! `.npy` files ([`npy`]), a line diff of two texts ([`diff`]), small-sample statistics ([`stats`]),
//! a small `.zip` writer ([`zip_writer`]) and work over a slice on every core ([`par`]).

pub mod diff;
pub mod math;
pub mod npy;
pub mod par;
pub mod rng;
pub mod ron_to_json;
pub mod stats;
pub mod zip_writer;
