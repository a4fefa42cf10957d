//! What one step pays, all over the track: the reward of a step taken at each point of a grid
//! over the lap (stations along the centre line) and the road's width (shares of the half
//! width to each side), at one heading offset from the centre line's direction and one speed
//! — and, at one spot, against steering and speed ([`action_grid`]).
//!
//! Each grid point is a *probe*: two calls of a fresh run, the step before (the car a step's
//! travel behind on the same heading, steering straight) and the step at the point, and the
//! probe's value is what the second call pays. Rewards that read the last step (the paper's
//! ΔProgress and Δsteering) then see a step as in an episode. The episode is one started at
//! the start line that has driven to the point at this speed (`steps` counts the steps it
//! took; a point within a step of the line starts its episode a step behind it). The objects
//! of the race stand where they stand at the start.
//!
//! A design pays each probe from a fresh engine. A Python run costs a round trip (and a
//! module per run), so a Python file pays the whole grid in one run and one request, the probes
//! in order ([`pay`] chooses by [`RewardFunction::prefers_batches`]): a file that keeps state
//! in its globals carries it from probe to probe.
//!
//! ```
//! use reward_studio::analysis::landscape::{LandscapeSettings, landscape_grid, pay};
//! use reward_studio::reward::presets;
//! use reward_studio::sim::Simulator;
//! use reward_studio::track::catalog;
//! let track = catalog::find("reinvent_base").unwrap().load().unwrap();
//! let sim = Simulator::new(&track);
//! let grid = landscape_grid(&sim, &LandscapeSettings::default());
//! let values = pay(&presets::preset("centerline").unwrap(), &grid.probes).unwrap();
//! // The centre-line sample pays 1 on the centre line and 0.1 at 80 % of the half width.
//! let centre = grid.shares.len() / 2;
//! assert_eq!(values[grid.index(3, centre)], 1.0);
//! assert_eq!(values[grid.index(3, 1)], 0.1);
//! ```

use std::sync::Arc;

use glam::DVec2;

use crate::deepracer::STEP_SECS;
use crate::deepracer::action_space::{Action, ActionSpace};
use crate::deepracer::objects::Scene;
use crate::deepracer::params::{BasePose, Params, ParamsBuilder};
use crate::reward::{RewardFailure, RewardProgram};
use crate::sim::Simulator;
use crate::track::Track;
use crate::util::math;

/// The grid of a landscape.
#[derive(Clone, Debug, PartialEq)]
pub struct LandscapeSettings {
    /// The commanded speed of every probe (m/s).
    pub speed_mps: f64,
    /// The car's heading against the centre line's direction (degrees, + = to the left).
    pub heading_offset_deg: f64,
    /// The most stations along the lap (they are at least 0.1 m apart).
    pub max_stations: usize,
    /// Shares of the half width across the road, from the right border (-1) to the left (+1).
    pub offsets: usize,
}

impl Default for LandscapeSettings {
    fn default() -> Self {
        Self {
            speed_mps: 1.0,
            heading_offset_deg: 0.0,
            max_stations: 300,
            offsets: 11,
        }
    }
}

/// One step paid at one spot: the step before it and the step itself.
#[derive(Clone, Debug, PartialEq)]
pub struct Probe {
    /// The front point of the car at the probe (what `x`, `y` say).
    pub point_m: DVec2,
    pub before: Params,
    pub at: Params,
}

/// The probes over the track, station by station, each across the road.
#[derive(Clone, Debug, PartialEq)]
pub struct LandscapeGrid {
    /// Arc length of each station along the centre line (m).
    pub stations_m: Vec<f64>,
    /// The shares of the half width (-1 right border … +1 left border).
    pub shares: Vec<f64>,
    /// Row-major: station `i`, share `j` at [`Self::index`].
    pub probes: Vec<Probe>,
}

impl LandscapeGrid {
    pub fn index(&self, station: usize, share: usize) -> usize {
        station * self.shares.len() + share
    }
}

/// The landscape's probes on `sim`'s track (its direction and the race's objects).
pub fn landscape_grid(sim: &Simulator<'_>, settings: &LandscapeSettings) -> LandscapeGrid {
    let length_m = sim.track.length_m();
    let count = ((length_m / 0.1).floor() as usize).clamp(2, settings.max_stations.max(2));
    let spacing_m = length_m / count as f64;
    let stations_m: Vec<f64> = (0..count).map(|i| (i as f64 + 0.5) * spacing_m).collect();
    let n = settings.offsets.max(2);
    let shares: Vec<f64> = (0..n)
        .map(|j| -1.0 + 2.0 * j as f64 / (n - 1) as f64)
        .collect();
    let heading_offset_rad = settings.heading_offset_deg.to_radians();
    let scene = sim.scene_at_start(0);
    let mut probes = Vec::with_capacity(stations_m.len() * shares.len());
    for &s_m in &stations_m {
        for &share in &shares {
            let point_m = spot(sim.track, s_m, share);
            let yaw_rad = centre_yaw_rad(sim.track, s_m) + heading_offset_rad;
            probes.push(probe(
                sim,
                &scene,
                point_m,
                yaw_rad,
                s_m,
                settings.speed_mps,
                0.0,
            ));
        }
    }
    LandscapeGrid {
        stations_m,
        shares,
        probes,
    }
}

/// What the reward pays at one spot against steering and speed.
#[derive(Clone, Debug, PartialEq)]
pub struct ActionGrid {
    pub steerings_deg: Vec<f64>,
    pub speeds_mps: Vec<f64>,
    /// Row-major: speed `i`, steering `j` at `i * steerings_deg.len() + j`.
    pub probes: Vec<Probe>,
    /// The action space's actions (a continuous space's corners and centre).
    pub actions: Vec<Action>,
}

/// The probes at station `s_m`, share `share` of the half width and `heading_offset_deg`, over
/// `space`'s steering range (13 angles) and speed range (9 speeds, or one when it has one).
pub fn action_grid(
    sim: &Simulator<'_>,
    s_m: f64,
    share: f64,
    heading_offset_deg: f64,
    space: &ActionSpace,
) -> ActionGrid {
    let (low_deg, high_deg) = steering_range_deg(space);
    let (low_mps, high_mps) = (space.min_speed_mps(), space.max_speed_mps());
    let spread = |low: f64, high: f64, n: usize| -> Vec<f64> {
        if high <= low {
            return vec![low];
        }
        (0..n)
            .map(|i| low + (high - low) * i as f64 / (n - 1) as f64)
            .collect()
    };
    let steerings_deg = spread(low_deg, high_deg, 13);
    let speeds_mps = spread(low_mps, high_mps, 9);
    let point_m = spot(sim.track, s_m, share);
    let yaw_rad = centre_yaw_rad(sim.track, s_m) + heading_offset_deg.to_radians();
    let scene = sim.scene_at_start(0);
    let mut probes = Vec::with_capacity(steerings_deg.len() * speeds_mps.len());
    for &speed in &speeds_mps {
        for &steering in &steerings_deg {
            probes.push(probe(sim, &scene, point_m, yaw_rad, s_m, speed, steering));
        }
    }
    let actions = match space {
        ActionSpace::Discrete { actions } => actions.clone(),
        ActionSpace::Continuous { .. } => space.candidates(3, 3),
    };
    ActionGrid {
        steerings_deg,
        speeds_mps,
        probes,
        actions,
    }
}

fn steering_range_deg(space: &ActionSpace) -> (f64, f64) {
    match space {
        ActionSpace::Continuous {
            steering_angle_deg, ..
        } => (steering_angle_deg.low, steering_angle_deg.high),
        ActionSpace::Discrete { actions } => actions.iter().fold((0.0, 0.0), |(lo, hi), a| {
            (lo.min(a.steering_angle_deg), hi.max(a.steering_angle_deg))
        }),
    }
}

/// The point `share` of the half width to the left (+) or right (−) of the centre line at arc
/// length `s_m`, the half width measured to that side's border.
pub fn spot(track: &Track, s_m: f64, share: f64) -> DVec2 {
    let centre = track.centre_line();
    let projection = centre.project(centre.interpolate(s_m));
    let point = centre.interpolate_near(s_m, projection.segment);
    let (inner, outer) = track.border_points_m(point, projection.segment);
    let left = centre_yaw_rad(track, s_m);
    let normal = DVec2::new(-math::sin(left), math::cos(left));
    let (left_m, right_m) = if (inner - point).dot(normal) > 0.0 {
        (inner, outer)
    } else {
        (outer, inner)
    };
    let border = if share >= 0.0 { left_m } else { right_m };
    point + (border - point) * share.abs()
}

/// The station (arc length along the centre line, m) and the share of the half width (+ to
/// the left) of the point `p_m`, the share clamped to ±1: the inverse of [`spot`] on the road.
pub fn spot_of(track: &Track, p_m: DVec2) -> (f64, f64) {
    let centre = track.centre_line();
    let projection = centre.project(p_m);
    let s_m = projection.s_m;
    let on = centre.interpolate_near(s_m, projection.segment);
    let yaw = centre_yaw_rad(track, s_m);
    let normal = DVec2::new(-math::sin(yaw), math::cos(yaw));
    let left = (p_m - on).dot(normal) >= 0.0;
    let border = spot(track, s_m, if left { 1.0 } else { -1.0 });
    let half_m = border.distance(on);
    let share = if half_m > 0.0 {
        (projection.distance_m / half_m).min(1.0)
    } else {
        0.0
    };
    (s_m, if left { share } else { -share })
}

/// The centre line's direction at arc length `s_m` (radians).
fn centre_yaw_rad(track: &Track, s_m: f64) -> f64 {
    let centre = track.centre_line();
    let length = centre.length_m();
    let ahead = centre.interpolate((s_m + 0.05).min(length));
    let behind = centre.interpolate((s_m - 0.05).max(0.0));
    let d = ahead - behind;
    math::atan2(d.y, d.x)
}

/// The probe of the car's front point at `point_m`, heading `yaw_rad`, commanding
/// `speed_mps` and `steering_deg`, its step before a step's travel behind, steering straight;
/// the objects of `scene` on the track.
fn probe(
    sim: &Simulator<'_>,
    scene: &Option<Arc<Scene>>,
    point_m: DVec2,
    yaw_rad: f64,
    s_m: f64,
    speed_mps: f64,
    steering_deg: f64,
) -> Probe {
    let track = sim.track;
    let travel_m = speed_mps.max(0.0) * STEP_SECS;
    let (sin, cos) = math::sin_cos(yaw_rad);
    let before_m = point_m - DVec2::new(cos, sin) * travel_m;
    let s_before_m = s_m - travel_m;
    let length_m = track.length_m();
    // An episode from the line, or from a step behind it for a point within a step of it.
    let start_fraction = if s_before_m < 0.0 {
        (s_before_m / length_m).rem_euclid(1.0)
    } else {
        0.0
    };
    let steps_before = if travel_m > 0.0 && s_before_m > 0.0 {
        2.0 + (s_before_m / travel_m).floor()
    } else {
        2.0
    };
    // The progress a step before the step before: the episode is under way.
    let earlier_pct = (100.0 * (s_before_m - travel_m) / length_m).max(0.0);
    let mut builder = ParamsBuilder::new(track, start_fraction)
        .with_is_reversed(sim.is_reversed)
        .with_scene(scene.clone())
        .with_prev_progress(earlier_pct);
    let before = builder.params(
        &BasePose::from_front_point(before_m, yaw_rad),
        speed_mps,
        0.0,
        steps_before,
        None,
    );
    let at = builder.params(
        &BasePose::from_front_point(point_m, yaw_rad),
        speed_mps,
        steering_deg,
        steps_before + 1.0,
        None,
    );
    Probe {
        point_m,
        before,
        at,
    }
}

/// What `program` pays at each probe: a fresh run per probe, or, for a reward whose calls
/// are better sent in batches (a Python file), one run for them all, in order.
pub fn pay(program: &dyn RewardProgram, probes: &[Probe]) -> Result<Vec<f64>, RewardFailure> {
    let first = program.start()?;
    let runs = probe_runs(probes, first.prefers_batches());
    let mut first = Some(first);
    let mut totals = Vec::with_capacity(runs.len());
    for calls in &runs {
        let mut run = match first.take() {
            Some(run) => run,
            None => program.start()?,
        };
        let refs: Vec<&Params> = calls.iter().collect();
        match run.call_many(&refs) {
            (_, Some(failure)) => return Err(failure),
            (paid, None) => totals.push(paid.iter().map(|b| b.total).collect()),
        }
    }
    Ok(values_of_runs(&totals))
}

/// The probes' calls as runs: a run of two calls (before, at) per probe, or, `in_one_run`,
/// one run of them all (before, at, before, at…).
pub fn probe_runs(probes: &[Probe], in_one_run: bool) -> Vec<Vec<Params>> {
    let pair = |p: &Probe| [p.before.clone(), p.at.clone()];
    if in_one_run {
        vec![probes.iter().flat_map(pair).collect()]
    } else {
        probes.iter().map(|p| pair(p).to_vec()).collect()
    }
}

/// The probes' values from the totals of [`probe_runs`]'s runs, in order: each run's every
/// second call.
pub fn values_of_runs(runs: &[Vec<f64>]) -> Vec<f64> {
    runs.iter()
        .flat_map(|run| run.iter().skip(1).step_by(2).copied())
        .collect()
}

/// The least and the greatest finite value (what a map's colours span), `None` when none is.
///
/// ```
/// use reward_studio::analysis::landscape::finite_range;
/// assert_eq!(finite_range(&[2.0, f64::NAN, -1.0, 0.5]), Some((-1.0, 2.0)));
/// assert_eq!(finite_range(&[f64::INFINITY]), None);
/// ```
pub fn finite_range(values: &[f64]) -> Option<(f64, f64)> {
    values
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(None, |range, v| match range {
            None => Some((v, v)),
            Some((low, high)) => Some((f64::min(low, v), f64::max(high, v))),
        })
}
