//! Simulation: the calibrated car ([`car`]), episodes exactly as DeepRacer runs them
//! ([`Simulator`], [`Episode`]), the [`Driver`] trait a driver or policy implements, the replay
//! of a logged episode ([`replay`]), the fit of the car model to a log ([`calibration`]) and
//! smoothness split by curves and straights ([`segments`]).

pub mod calibration;
pub mod car;
mod driver;
mod episode;
pub mod replay;
pub mod segments;
mod simulator;

pub use driver::{Driver, DriverView};
pub use episode::{
    Episode, EpisodeMetrics, EpisodeSummary, Status, TraceStep, discounted_returns, front_points_m,
};
pub use simulator::{
    CrashResets, DEFAULT_MAX_STEPS, IMMOBILE_DISTANCE_M, Simulator, TERMINATION_COUNT,
};
