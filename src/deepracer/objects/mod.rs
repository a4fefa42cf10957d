//! Boxes and bot cars on the track as DeepRacer's simulator has them (`OBJECTS.md`, the
//! contract): the lanes they sit on ([`lanes`]), where a layout puts them ([`layout`]), the
//! rectangles the crash test and the camera use ([`rect`]), the camera's frustum ([`camera`]),
//! the bot cars' motion ([`bots`]), and the object keys of `params` ([`keys`]).
//!
//! Objects are listed as the simulator lists them (OBJECTS.md §4.7): the obstacles in their
//! layout's order, then the bot cars; index `i` of every `params` list is object `i`.

pub mod bots;
pub mod camera;
pub mod keys;
pub mod lanes;
pub mod layout;
pub mod rect;
pub mod scenario;

pub use bots::{BotPaths, Bots, Traffic};
pub use keys::{ObjectKeys, Scene, TrackTables};
pub use lanes::{Lane, Lanes, Pose};
pub use layout::FixedObstacle;
pub use scenario::{ObstacleLayout, Obstacles, Race, RaceType, Scenario};

/// What an object is: it sets its rectangle (OBJECTS.md §3) and how `params` reports it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObjectKind {
    /// A box obstacle (any `OBSTACLE_TYPE`: they share one rectangle).
    Box,
    /// A bot car, or an obstacle with `IS_OBSTACLE_BOT_CAR`.
    BotCar,
}

/// One object on the track: what it is and where it stands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Object {
    pub kind: ObjectKind,
    /// A box's centre, a bot's base_link; `yaw_rad` its lane's direction (a box) or its
    /// direction of travel (a bot).
    pub pose: Pose,
}

impl Object {
    /// The height the simulator gives its pose (`OBSTACLE_Z`, `BOT_CAR_Z`): where the camera
    /// test puts the pose's point.
    pub fn height_m(&self) -> f64 {
        match self.kind {
            ObjectKind::Box => 0.1,
            ObjectKind::BotCar => 0.0,
        }
    }

    /// Its logical rectangle (OBJECTS.md §3).
    pub fn rect(&self) -> rect::Rect {
        let (length_m, width_m) = match self.kind {
            ObjectKind::Box => rect::BOX_LENGTH_WIDTH_M,
            ObjectKind::BotCar => rect::CAR_LENGTH_WIDTH_M,
        };
        rect::Rect::new(self.pose.position_m, self.pose.yaw_rad, length_m, width_m)
    }
}
