//! The "Train for real" window's bundle: the training the state describes, as the chosen
//! target takes it, built when the window asks and kept while nothing it reads changes.

use crate::app::live::ExportPreview;
use crate::app::state::State;
use crate::export::bundle::{Bundle, BundleError, BundleRequest, Target, bundle, name_of};
use crate::track::catalog;
use crate::track::source::TrackSource;

/// The last request and what it gave.
#[derive(Default)]
pub struct LiveBundle {
    cached: Option<(BundleRequest, Result<Bundle, BundleError>)>,
}

impl LiveBundle {
    /// The bundle of `request`: the kept one when the request is the same.
    pub fn get(&mut self, request: &BundleRequest) -> &Result<Bundle, BundleError> {
        if self.cached.as_ref().is_none_or(|(kept, _)| kept != request) {
            self.cached = Some((request.clone(), bundle(request)));
        }
        &self.cached.as_ref().expect("just set").1
    }

    /// The last bundle built, for the page's status.
    pub fn last(&self) -> Option<&Result<Bundle, BundleError>> {
        self.cached.as_ref().map(|(_, built)| built)
    }
}

/// The training the state describes, or why the targets cannot take it (a track of the
/// user's own, a design that does not export).
pub fn request_of(state: &State, export: &ExportPreview) -> Result<BundleRequest, String> {
    let settings = &state.bundle;
    let TrackSource::Builtin { stem } = &state.track else {
        return Err(
            "DeepRacer for Cloud and DeepRacer-on-AWS train on their own tracks only: pick a \
             built-in track (this one is drawn or from a file)"
                .to_owned(),
        );
    };
    let track = catalog::find(stem).ok_or_else(|| format!("{stem} is not a built-in track"))?;
    let (reward, reward_origin, short) = match state.active_python() {
        Some(python) => (
            python.code.clone(),
            python.short_name().to_owned(),
            python.short_name().trim_end_matches(".py").to_owned(),
        ),
        None => match &export.result {
            Ok(text) => {
                let name = state.design.name.trim();
                let short = if name.is_empty() { "design" } else { name };
                (
                    text.clone(),
                    format!("the {short} design"),
                    short.to_owned(),
                )
            }
            Err(e) => return Err(format!("the design does not export: {e}")),
        },
    };
    let name = match settings.name.trim() {
        "" => name_of(&[&short, track.file_stem]),
        given => given.to_owned(),
    };
    Ok(BundleRequest {
        target: settings.target,
        name,
        track,
        reversed: state.reverse,
        reward,
        reward_origin,
        action_space: state.action_space.clone(),
        sensors: settings.sensors,
        hyperparameters: state.driver.hyperparameters.clone(),
        scenario: state.race.scenario(),
        // DeepRacer-on-AWS chooses its own workers.
        workers: match settings.target {
            Target::Drfc => settings.workers,
            Target::Droa => 1,
        },
        minutes: settings.minutes,
    })
}
