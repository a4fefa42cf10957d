//! [`DriverSpec`]: a driver as the app's driver panel and the CLI's `--driver` describe it, and
//! the one place that turns such a description into a driver; [`EpisodeSource`]: what drives
//! an episode — a driver, a policy, or a logged episode replayed.

use serde::{Deserialize, Serialize};

use crate::deepracer::simtrace::LogRow;
use crate::drivers::{Greedy, PurePursuit, SpeedPlan, racing_line};
use crate::policy::{Policy, PolicyDriver};
use crate::raceline::RacingLine;
use crate::reward::RewardFunction;
use crate::sim::replay::{replay_episodes_in, replay_scene};
use crate::sim::{Driver, Episode, Simulator};

/// How pure pursuit chooses its speed, before the action space is known.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "mode", rename_all = "snake_case")]
pub enum SpeedChoice {
    /// `v = min(v_max, √(a_lat/κ_max))`, v_max the action space's top speed.
    Curvature {
        max_lateral_accel_mps2: f64,
    },
    Constant {
        speed_mps: f64,
    },
}

/// A driver by its settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "driver", rename_all = "snake_case")]
pub enum DriverSpec {
    PurePursuit {
        lookahead_m: f64,
        speed: SpeedChoice,
        /// Steer round the boxes on the track ([`PurePursuit::avoid_objects`]); settings saved
        /// before it read as on.
        #[serde(default = "avoids_objects")]
        avoid_objects: bool,
    },
    /// The best reward over the next `horizon_steps` (1 to 10) when held.
    Greedy { horizon_steps: u32 },
    /// Pure pursuit on the racing line at its speed profile, cornering at `grip_share` of the
    /// car's grip (the reference lap; [`crate::raceline::DEFAULT_GRIP_SHARE`]).
    RacingLine { lookahead_m: f64, grip_share: f64 },
}

fn avoids_objects() -> bool {
    true
}

impl Default for DriverSpec {
    /// Pure pursuit 0.5 m ahead with the curvature speed plan at 2 m/s².
    fn default() -> Self {
        Self::PurePursuit {
            lookahead_m: 0.5,
            speed: SpeedChoice::Curvature {
                max_lateral_accel_mps2: 2.0,
            },
            avoid_objects: true,
        }
    }
}

impl DriverSpec {
    /// The driver for `sim`, mapped onto its action space (whose top speed caps the curvature
    /// speed plan). The racing-line driver follows `line` when given (callers that run many
    /// episodes compute it once), else the default line of `sim`'s track, car and action
    /// space — or, where no line fits, the centre line at the curvature speed plan.
    pub fn build(&self, sim: &Simulator<'_>, line: Option<&RacingLine>) -> Box<dyn Driver> {
        let action_space = &sim.action_space;
        match *self {
            Self::PurePursuit {
                lookahead_m,
                speed,
                avoid_objects,
            } => {
                let plan = match speed {
                    SpeedChoice::Curvature {
                        max_lateral_accel_mps2,
                    } => SpeedPlan::Curvature {
                        max_speed_mps: action_space.max_speed_mps(),
                        max_lateral_accel_mps2,
                        preview_m: 1.0,
                    },
                    SpeedChoice::Constant { speed_mps } => SpeedPlan::Constant { speed_mps },
                };
                let mut driver = PurePursuit::new(lookahead_m, plan);
                driver.avoid_objects = avoid_objects;
                Box::new(driver)
            }
            Self::Greedy { horizon_steps } => Box::new(Greedy {
                horizon_steps: horizon_steps.clamp(1, 10),
                ..Greedy::default()
            }),
            Self::RacingLine {
                lookahead_m,
                grip_share,
            } => {
                let limits = racing_line::limits_of(sim);
                match racing_line::given_or_own(sim, line) {
                    Some(line) => Box::new(racing_line::racing_line_driver(
                        &line,
                        &limits,
                        lookahead_m,
                        grip_share,
                    )),
                    None => Self::default().build(sim, None),
                }
            }
        }
    }
}

/// What drives an episode.
#[derive(Clone, Copy, Debug)]
pub enum EpisodeSource<'a> {
    /// A driver by its settings, with the racing line it follows when it is the racing-line
    /// driver (see [`DriverSpec::build`]).
    Drive(DriverSpec, Option<&'a RacingLine>),
    Policy(&'a Policy),
    /// The rows of one logged episode, replayed and re-scored (the poses come from the log).
    Replay(&'a [LogRow]),
}

impl EpisodeSource<'_> {
    /// One episode from the start line paid by `engine` (a replay: the logged episode, which
    /// is empty only for no rows).
    pub fn run(&self, sim: &Simulator<'_>, engine: &mut dyn RewardFunction) -> Episode {
        match *self {
            Self::Drive(spec, line) => sim.run_episode(spec.build(sim, line).as_mut(), engine, 0.0),
            Self::Policy(policy) => {
                sim.run_episode(&mut PolicyDriver::new(policy, sim.track), engine, 0.0)
            }
            // The simulator's boxes on the replayed track when they are a fixed layout (the
            // logs do not hold the objects' poses otherwise).
            Self::Replay(rows) => {
                let scene = replay_scene(sim.track, &sim.scenario()).ok().flatten();
                replay_episodes_in(sim.track, rows, engine, scene.as_ref())
            }
            .into_iter()
            .next()
            .unwrap_or_default(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reward::{RewardEngine, presets};
    use crate::track::catalog;

    fn episode(sim: &Simulator<'_>, driver: &mut dyn Driver) -> Episode {
        let mut engine = RewardEngine::new(presets::preset("paper").unwrap());
        sim.run_episode(driver, &mut engine, 0.0)
    }

    #[test]
    fn a_spec_builds_the_driver_it_describes_on_the_action_space_in_use() {
        let track = catalog::find("reinvent_base").unwrap().load().unwrap();
        let mut sim = Simulator::new(&track);
        sim.max_steps = 60;
        // The default: continuous, 0.5–1 m/s: the plan's top speed is 1 m/s.
        assert_eq!(sim.action_space.max_speed_mps(), 1.0);
        let spec = DriverSpec::default();
        let mut by_hand = PurePursuit::new(
            0.5,
            SpeedPlan::Curvature {
                max_speed_mps: 1.0,
                max_lateral_accel_mps2: 2.0,
                preview_m: 1.0,
            },
        );
        assert_eq!(
            episode(&sim, spec.build(&sim, None).as_mut()),
            episode(&sim, &mut by_hand)
        );
        let mut engine = RewardEngine::new(presets::preset("paper").unwrap());
        assert_eq!(
            EpisodeSource::Drive(spec, None).run(&sim, &mut engine),
            episode(&sim, &mut by_hand)
        );
        let constant = DriverSpec::PurePursuit {
            lookahead_m: 0.7,
            speed: SpeedChoice::Constant { speed_mps: 0.8 },
            avoid_objects: true,
        };
        let mut by_hand = PurePursuit::new(0.7, SpeedPlan::Constant { speed_mps: 0.8 });
        assert_eq!(
            episode(&sim, constant.build(&sim, None).as_mut()),
            episode(&sim, &mut by_hand)
        );
    }

    #[test]
    fn the_greedy_horizon_is_held_to_one_to_ten_steps() {
        let track = catalog::find("reinvent_base").unwrap().load().unwrap();
        let mut sim = Simulator::new(&track);
        sim.max_steps = 12;
        let built = |horizon_steps| {
            episode(
                &sim,
                DriverSpec::Greedy { horizon_steps }
                    .build(&sim, None)
                    .as_mut(),
            )
        };
        let by_hand = |horizon_steps| {
            episode(
                &sim,
                &mut Greedy {
                    horizon_steps,
                    ..Greedy::default()
                },
            )
        };
        assert_eq!(built(50), by_hand(10));
        assert_eq!(built(0), by_hand(1));
        assert_eq!(built(5), by_hand(5));
    }
}
