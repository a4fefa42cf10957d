//! The AWS sample reward functions (DEEPRACER.md §11), on [`Params`].

use crate::params::Params;

/// Sample 1, "follow the centre line" — also the simulator's default reward and the one every
/// evaluation is scored with. Markers at 0.1, 0.25 and 0.5 × track_width give 1.0, 0.5 and 0.1;
/// beyond them 1e-3.
///
/// ```
/// # use reward_studio::{catalog, params::{BasePose, ParamsBuilder}, samples::centre_line};
/// # let track = catalog::find("reinvent_base").unwrap().load().unwrap();
/// # let mut builder = ParamsBuilder::new(&track, 0.0);
/// let mut params = builder.params(&BasePose::spawn(&track, 0.0), 1.0, 0.0, 2.0, None);
/// params.distance_from_center = 0.2 * params.track_width;
/// assert_eq!(centre_line(&params), 0.5);
/// ```
pub fn centre_line(params: &Params) -> f64 {
    let marker_1 = 0.1 * params.track_width;
    let marker_2 = 0.25 * params.track_width;
    let marker_3 = 0.5 * params.track_width;
    let d = params.distance_from_center;
    if d <= marker_1 {
        1.0
    } else if d <= marker_2 {
        0.5
    } else if d <= marker_3 {
        0.1
    } else {
        1e-3
    }
}
