//! Which built-in track a run was recorded on: by the logged `track_len` at the precision the
//! log prints it, else among the tracks its world name names (or, with none, those within 1 %
//! of its length) by how well the logged positions fit each — and whether the run was recorded
//! on another version of the track file (another length, rotated waypoint indices).

use glam::DVec2;

use crate::deepracer::simtrace::LogRow;
use crate::track::Track;
use crate::track::catalog::{self, Entry, logged_length_matches};

/// Rows looked at: evenly spaced through the log, prepare rows left out.
const SAMPLE_ROWS: usize = 400;

/// How the track was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MatchedBy {
    /// The logged `track_len` is the file's centre-line length.
    Length,
    /// The world name (or the length, within 1 %) gave candidates; the positions chose.
    Positions,
}

/// The track a run was recorded on, and how sure that is.
#[derive(Clone, Debug)]
pub struct TrackMatch {
    pub entry: &'static Entry,
    pub by: MatchedBy,
    /// `track_len` as logged (its first row's).
    pub logged_length_m: f64,
    /// The built-in file's centre-line length.
    pub file_length_m: f64,
    /// Mean distance of the sampled positions from the centre line.
    pub mean_offset_m: f64,
    /// Share of the sampled positions on the road.
    pub on_road_share: f64,
    /// The logged `closest_waypoint` is the file's plus this (mod the waypoint count) in most
    /// rows; `Some(0)` when they agree.
    pub waypoint_rotation: Option<usize>,
}

impl TrackMatch {
    /// Whether the log was recorded on another version of the file: a length that differs
    /// by more than a millimetre at the printed precision, or rotated waypoint indices.
    pub fn other_version(&self) -> bool {
        !logged_length_matches(self.logged_length_m, self.file_length_m)
            && (self.logged_length_m - self.file_length_m).abs() > 1e-3
            || self.waypoint_rotation.is_some_and(|k| k != 0)
    }

    /// What a user should know, when the file is not the one the run was recorded on.
    pub fn note(&self) -> Option<String> {
        if !self.other_version() {
            return None;
        }
        let mut parts = Vec::new();
        if !logged_length_matches(self.logged_length_m, self.file_length_m) {
            parts.push(format!(
                "its track_len is {} m, the built-in {} is {:.3} m long",
                trim_float(self.logged_length_m),
                self.entry.file_stem,
                self.file_length_m
            ));
        }
        if let Some(k) = self.waypoint_rotation.filter(|&k| k != 0) {
            parts.push(format!(
                "its closest_waypoint indices are the file's shifted by {k}"
            ));
        }
        Some(format!(
            "recorded on another version of this track ({}); replayed on the built-in \
             geometry, so progress and waypoints differ a little from the log's",
            parts.join("; ")
        ))
    }
}

/// A length as the log printed it (three decimals are enough to tell versions apart).
fn trim_float(v: f64) -> String {
    format!("{v:.3}")
}

/// The built-in track `rows` were recorded on; `world_name` (`WORLD_NAME` from the logs)
/// narrows the candidates when the length does not decide. `None` when no candidate is near.
///
/// ```
/// # let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"),
/// #     "/../shared/logs/drona-continuous-training-simtrace-0-iteration.csv")).unwrap();
/// use reward_studio::deepracer::run::track_match::{MatchedBy, identify};
/// let log = reward_studio::deepracer::simtrace::parse_log(&text).unwrap();
/// let found = identify(&log.rows, None).unwrap();
/// assert_eq!(found.entry.file_stem, "reInvent2019_wide_cw"); // not _ccw: same length
/// assert_eq!((found.by, found.note()), (MatchedBy::Length, None));
/// ```
pub fn identify(rows: &[LogRow], world_name: Option<&str>) -> Option<TrackMatch> {
    let logged = logged_length_m(rows)?;
    let (candidates, by) = candidates_for(logged, world_name);
    let sample = sample_rows(rows);
    let mut best: Option<(TrackMatch, (bool, f64))> = None;
    for entry in candidates {
        let Ok(track) = entry.load() else { continue };
        let fit = fit(&track, &sample);
        let score = (fit.against_share > 0.5, fit.mean_offset_m);
        if best.as_ref().is_none_or(|(_, b)| score < *b) {
            let found = TrackMatch {
                entry,
                by,
                logged_length_m: logged,
                file_length_m: track.length_m(),
                mean_offset_m: fit.mean_offset_m,
                on_road_share: fit.on_road_share,
                waypoint_rotation: fit.rotation,
            };
            best = Some((found, score));
        }
    }
    best.map(|(found, _)| found)
}

/// The built-in tracks [`identify`] fits `rows` against, and how it would have found the one it
/// picks: decided from the logged `track_len` and `world_name` and each entry's
/// [`Entry::centre_length_m`] alone, so that the web app can fetch just these files first
/// ([`Entry::is_available`]). Empty when `rows` is.
pub fn candidates(rows: &[LogRow], world_name: Option<&str>) -> (Vec<&'static Entry>, MatchedBy) {
    match logged_length_m(rows) {
        Some(logged) => candidates_for(logged, world_name),
        None => (Vec::new(), MatchedBy::Length),
    }
}

/// `track_len` as logged: the first driving row's (the first row's when none drives).
fn logged_length_m(rows: &[LogRow]) -> Option<f64> {
    rows.iter()
        .find(|r| !r.is_prepare_or_pause())
        .or(rows.first())
        .map(|r| r.track_len_m)
}

fn candidates_for(logged: f64, world_name: Option<&str>) -> (Vec<&'static Entry>, MatchedBy) {
    let by_length: Vec<&'static Entry> = catalog::entries()
        .iter()
        .filter(|e| logged_length_matches(logged, e.centre_length_m()))
        .collect();
    if !by_length.is_empty() {
        return (by_length, MatchedBy::Length);
    }
    let named: Vec<&'static Entry> = world_name
        .map(|name| {
            catalog::entries()
                .iter()
                .filter(|e| {
                    e.file_stem == name
                        || e.file_stem
                            .strip_prefix(name)
                            .is_some_and(|rest| rest == "_cw" || rest == "_ccw")
                })
                .collect()
        })
        .unwrap_or_default();
    let named = if named.is_empty() {
        catalog::entries()
            .iter()
            .filter(|e| (e.centre_length_m() - logged).abs() <= 0.01 * logged)
            .collect()
    } else {
        named
    };
    (named, MatchedBy::Positions)
}

fn sample_rows(rows: &[LogRow]) -> Vec<&LogRow> {
    let driving: Vec<&LogRow> = rows.iter().filter(|r| !r.is_prepare_or_pause()).collect();
    let step = driving.len().div_ceil(SAMPLE_ROWS).max(1);
    driving.into_iter().step_by(step).collect()
}

struct Fit {
    mean_offset_m: f64,
    on_road_share: f64,
    /// Share of rows heading against the track's direction.
    against_share: f64,
    rotation: Option<usize>,
}

fn fit(track: &Track, sample: &[&LogRow]) -> Fit {
    let waypoints = track.waypoints_m();
    let n = waypoints.len();
    let length = track.length_m();
    let mut offset = 0.0;
    let mut on_road = 0usize;
    let mut against = 0usize;
    let mut rotations = vec![0usize; n];
    for row in sample {
        let p = DVec2::new(row.x_m, row.y_m);
        let projection = track.centre_line().project(p);
        offset += projection.distance_m;
        on_road += usize::from(track.road_contains(p));
        let [prev, next] = track.closest_waypoints(projection.s_m / length);
        let tangent = waypoints[next] - waypoints[prev];
        let heading = DVec2::from_angle(row.yaw_deg.to_radians());
        against += usize::from(tangent.dot(heading) < 0.0);
        // The CSV's closest_waypoint: the nearer of the pair (DEEPRACER.md §4.2).
        let file_closest = if p.distance(waypoints[next]) < p.distance(waypoints[prev]) {
            next
        } else {
            prev
        };
        rotations[(row.closest_waypoint + n - file_closest % n) % n] += 1;
    }
    let count = sample.len().max(1) as f64;
    let (rotation, votes) = rotations
        .iter()
        .enumerate()
        .max_by_key(|(_, v)| **v)
        .map_or((0, 0), |(k, v)| (k, *v));
    Fit {
        mean_offset_m: offset / count,
        on_road_share: on_road as f64 / count,
        against_share: against as f64 / count,
        rotation: (votes as f64 >= 0.5 * count).then_some(rotation),
    }
}
