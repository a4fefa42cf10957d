//! The racing line of a track checked against the track itself (natively and in the
//! browser): closed, once round, on the road less the margin between its points (by a scan
//! of every border segment at sample points, not the line module's own exact check), no
//! slower than the centre line under the same car, and drivable everywhere.

use glam::DVec2;
use reward_studio::raceline::{self, LineSettings, Plan};
use reward_studio::sim::car::CarModel;
use reward_studio::track::Track;

/// The calibrated car with the full DeepRacer speed range.
pub fn limits() -> raceline::CarLimits {
    CarModel::default().limits(0.1, 4.0)
}

/// Points checked per segment of the line.
const SAMPLES: usize = 8;

/// The least clearance from the borders over the closed line, sampled along every segment,
/// each distance found by a scan of every border segment; `None` if a point is off the road.
fn least_clearance_m(track: &Track, line: &[DVec2]) -> Option<f64> {
    let n = line.len();
    let mut least = f64::INFINITY;
    for i in 0..n {
        for k in 0..SAMPLES {
            let p = line[i].lerp(line[(i + 1) % n], k as f64 / SAMPLES as f64);
            if !track.road_contains(p) {
                return None;
            }
            let d = track
                .inner_line()
                .project(p)
                .distance_m
                .min(track.outer_line().project(p).distance_m);
            least = least.min(d);
        }
    }
    Some(least)
}

/// The line's total turning: ±2π for a simple loop driven once.
fn winding_rad(line: &[DVec2]) -> f64 {
    let n = line.len();
    (0..n)
        .map(|i| {
            let a = line[(i + 1) % n] - line[i];
            let b = line[(i + 2) % n] - line[(i + 1) % n];
            a.perp_dot(b).atan2(a.dot(b))
        })
        .sum()
}

/// What is wrong with the default line of `track` (named `name`), and the plan if one came
/// with the seconds it took.
pub fn check(name: &str, track: &Track) -> (Vec<String>, Option<(Plan, f64)>) {
    let settings = LineSettings::default();
    let started = web_time::Instant::now();
    let plan = match raceline::plan(track, &settings, &limits()) {
        Ok(plan) => plan,
        Err(e) => return (vec![format!("{name}: {e}")], None),
    };
    let plan_secs = started.elapsed().as_secs_f64();
    let mut failures = Vec::new();
    let line = &plan.line.points_m;
    let spacing = plan.line.length_m() / line.len() as f64;
    let closing = line[line.len() - 1].distance(line[0]);
    if closing > 3.0 * spacing || closing < 1e-6 {
        failures.push(format!(
            "{name}: closing segment {closing} m, spacing {spacing}"
        ));
    }
    let turning = winding_rad(line).abs();
    if (turning - std::f64::consts::TAU).abs() > 1e-6 {
        failures.push(format!(
            "{name}: the line turns {turning} rad, not once round"
        ));
    }
    match least_clearance_m(track, line) {
        None => failures.push(format!("{name}: the line leaves the road")),
        Some(d) if d < settings.margin_m => failures.push(format!(
            "{name}: clearance {d} m < margin {}",
            settings.margin_m
        )),
        Some(_) => {}
    }
    let (line_s, centre_s) = (plan.line.lap_time_secs(), plan.centre.lap_time_secs);
    if line_s.is_nan() || line_s > centre_s {
        failures.push(format!(
            "{name}: line {line_s} s slower than centre {centre_s} s"
        ));
    }
    // The line kept laps no slower than any line tried, K1999's among them (which must
    // exist: it is the baseline the line is held to).
    let mut k1999_found = false;
    for (method, lap) in &plan.tried {
        match lap {
            Ok(secs) if line_s > *secs => failures.push(format!(
                "{name}: the line kept laps in {line_s} s, the {} line in {secs} s",
                method.label()
            )),
            Ok(_) => k1999_found |= *method == raceline::LineMethod::K1999,
            Err(e) => failures.push(format!("{name}: no {} line: {e}", method.label())),
        }
    }
    if !k1999_found {
        failures.push(format!("{name}: K1999's line was not tried"));
    }
    if plan.line.profile.too_tight > 0 {
        failures.push(format!(
            "{name}: {} points tighter than the car turns",
            plan.line.profile.too_tight
        ));
    }
    (failures, Some((plan, plan_secs)))
}
