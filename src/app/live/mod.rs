//! What is derived from the state, and the one place that knows what follows from what.
//!
//! A command changes the [`State`] (or the in-memory inputs: a loaded log, a policy file) and
//! says what it changed as a [`Changes`] set; [`Live::update`] recomputes exactly what depends
//! on it, in order:
//!
//! | changed | recomputed |
//! |---|---|
//! | drawing, action space | the drawing's checks (tight turns depend on the top speed) |
//! | design (or the Python reward, or which of the two is used) | the export preview, the Python file's host |
//! | track, design, driver, action space, policy | the training run (kept while its key holds), the live episode |
//! | (the Python host answered) | the live episode's rewards, the lesson, the comparison |
//! | any of those, or design A / the comparison mode | the comparison |
//!
//! The track itself is built by the caller ([`LoadedTrack::from_state_with`]) before the state
//! changes, because a track that does not load leaves everything as it was.

use std::sync::Arc;

pub mod audit;
pub mod bundle;
pub mod comparison;
pub mod drawing;
pub mod preview;
pub mod python;
pub mod racing_line;
pub mod run_analysis;
pub mod training;

pub use comparison::Comparison;
pub use python::LivePython;
pub use training::TrainingRun;

use crate::app::io::log_job::LoadedLog;
use crate::app::state::CompareMode;
use crate::app::state::{DriverKind, State};
use crate::deepracer::action_space::ActionSpace;
use crate::drivers::EpisodeSource;
use crate::export::{ExportError, ExportLine, export_python_with_line};
use crate::policy::Policy;
use crate::raceline::RacingLine;
use crate::reward::line::LineTable;
use crate::reward::{Design, RewardEngine, RewardSource};
use crate::sim::{Episode, Simulator};
use crate::track::Track;
use crate::track::catalog;
use crate::track::file as track_file;
use crate::track::source::TrackSource;
use crate::train::Algorithm;
use crate::train::ppo::Hyperparameters;

bitflags::bitflags! {
    /// What a command changed among the inputs of the derived data.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
    pub struct Changes: u8 {
        /// The track in use (`Live::track` is already the new one).
        const TRACK = 1;
        const DESIGN = 1 << 1;
        /// The driver settings, or a loaded log or policy file a driver uses.
        const DRIVER = 1 << 2;
        const ACTION_SPACE = 1 << 3;
        /// The editor's drawing.
        const DRAWING = 1 << 4;
        /// The trained policy learned more, or was forgotten.
        const POLICY = 1 << 5;
        /// Design A, the comparison's mode, or the policy kept for A.
        const COMPARISON = 1 << 6;
    }
}

impl Changes {
    pub const NONE: Self = Self::empty();

    /// The live episode depends on what changed.
    pub fn episode(self) -> bool {
        self.intersects(
            Self::TRACK | Self::DESIGN | Self::DRIVER | Self::ACTION_SPACE | Self::POLICY,
        )
    }
}

/// The inputs beside the state that the derived data reads (kept in memory, not persisted).
#[derive(Clone, Copy)]
pub struct Inputs<'a> {
    pub state: &'a State,
    pub log: Option<&'a LoadedLog>,
    /// A policy file the user loaded.
    pub loaded_policy: Option<&'a Policy>,
    /// The trained policy at the moment A was pinned (A's own trajectory drives it).
    pub pinned_policy: Option<&'a Policy>,
}

/// The exported Python of a design, or why the export was refused.
pub struct ExportPreview {
    pub result: Result<String, ExportError>,
}

impl ExportPreview {
    /// The export of `design`, its line terms against `line` (found for the track `track_id`,
    /// or why none was).
    pub fn of(
        design: &Design,
        line: &Result<Option<Arc<LineTable>>, String>,
        track_id: &str,
    ) -> Self {
        let result = match line {
            Err(why) => Err(ExportError::NoLine { why: why.clone() }),
            Ok(line) => {
                let line = line.as_deref().map(|table| ExportLine {
                    table,
                    track: track_id,
                });
                export_python_with_line(design, line)
            }
        };
        Self { result }
    }
}

/// Everything derived from the state and the inputs.
pub struct Live {
    pub track: LoadedTrack,
    /// The episode the current design, track and driver give.
    pub episode: Episode,
    /// The exported Python of the current design.
    pub export: ExportPreview,
    /// What the editor knows of the drawing.
    pub drawing: drawing::DrawingStatus,
    /// A's episodes while a design is pinned.
    pub comparison: Option<Comparison>,
    /// The trainer's run, while the trained-policy driver is chosen.
    pub training: Option<TrainingRun>,
    /// The Python reward, while it is the one in use.
    pub python: Option<LivePython>,
    /// A's Python file, while A is one: its scorers of B's trajectory and of its own.
    python_a: Option<PythonA>,
    /// The racing line, once the track view's overlay has asked for it.
    pub racing_line: racing_line::RacingLineCache,
    /// The action space fitted to the racing line last, with what the fit found.
    pub fitted_actions: Option<crate::drivers::racing_line::LineActions>,
    /// The loaded run's analysis (learning curves, heatmaps), re-scored by the design.
    pub run_analysis: run_analysis::RunAnalysisCache,
    /// The reward audit and its landscape, while shown.
    pub audit: audit::LiveAudit,
    /// The "Train for real" window's bundle, while shown.
    pub bundle: bundle::LiveBundle,
    /// The loaded run against the preview's training of it, when asked for.
    pub preview: preview::LivePreview,
}

/// A Python A's scorers.
struct PythonA {
    same: LivePython,
    own: LivePython,
}

impl Live {
    /// All of it, for `track` (built from `inputs.state`).
    pub fn new(track: LoadedTrack, inputs: Inputs<'_>) -> Self {
        let state = inputs.state;
        let mut live = Self {
            episode: Episode::default(),
            track,
            export: ExportPreview {
                result: Err(ExportError::NoLine { why: String::new() }),
            },
            drawing: drawing::DrawingStatus::of(&state.drawn, &state.action_space),
            comparison: None,
            training: None,
            python: None,
            python_a: None,
            racing_line: racing_line::RacingLineCache::default(),
            fitted_actions: None,
            run_analysis: run_analysis::RunAnalysisCache::default(),
            audit: audit::LiveAudit::default(),
            bundle: bundle::LiveBundle::default(),
            preview: preview::LivePreview::default(),
        };
        // The drawing is done; the rest follows from the track.
        live.update(Changes::TRACK | Changes::COMPARISON, inputs);
        live
    }

    /// Recompute what depends on `changes`; true when the live episode was run again.
    pub fn update(&mut self, changes: Changes, inputs: Inputs<'_>) -> bool {
        let state = inputs.state;
        if changes.contains(Changes::DRAWING) || changes.contains(Changes::ACTION_SPACE) {
            self.drawing = drawing::DrawingStatus::of(&state.drawn, &state.action_space);
        }
        if changes.contains(Changes::TRACK) {
            // A fit describes the track it was made on.
            self.fitted_actions = None;
        }
        if changes.contains(Changes::DESIGN)
            || changes.contains(Changes::TRACK)
            || changes.contains(Changes::ACTION_SPACE)
        {
            // The line terms' line is the track's, its speeds the action space's.
            let line = self.racing_line.reward_line(&self.track.track, state);
            let label = crate::export::track_label(&self.track.id, state.reverse);
            self.export = ExportPreview::of(&state.design, &line, &label);
        }
        if changes.contains(Changes::DESIGN) {
            self.python = match (state.active_python(), self.python.take()) {
                (None, _) => None,
                (Some(source), Some(live)) if live.source == *source => Some(live),
                (Some(source), _) => Some(LivePython::load(source)),
            };
        }
        if changes.episode() {
            self.update_training(state);
            let policy = match state.driver.kind {
                DriverKind::LoadedPolicy => inputs.loaded_policy,
                _ => self.training.as_ref().map(|run| &run.policy),
            };
            let reward_line = self.racing_line.paying_line(&self.track.track, state);
            let line = self.racing_line.line_for(&self.track.track, state);
            self.episode = match &mut self.python {
                None => simulate(
                    &self.track.track,
                    state,
                    inputs.log,
                    policy,
                    line,
                    reward_line,
                ),
                Some(python) => {
                    simulate_for_python(python, &self.track.track, state, inputs.log, policy, line)
                }
            };
            if let Some(run) = &mut self.training {
                training::update_lesson(run, &self.episode);
            }
        }
        if changes.episode() || changes.contains(Changes::COMPARISON) {
            self.update_comparison(inputs);
        }
        if changes.episode() {
            let line = self.racing_line.line_of_reward(&self.track.track, state);
            self.run_analysis
                .sync(inputs.log, &self.track.track, state.reward(), line);
        }
        changes.episode()
    }

    /// Take the Python host's answer for the live episode, once it has come (a host in the
    /// browser answers a few frames after [`Self::update`]); true when the episode changed.
    pub fn poll_python(&mut self, inputs: Inputs<'_>) -> bool {
        let mut changed = false;
        if let Some(paid) = self.python.as_mut().and_then(LivePython::poll) {
            self.episode = paid;
            if let Some(run) = &mut self.training {
                training::update_lesson(run, &self.episode);
            }
            self.update_comparison(inputs);
            changed = true;
        }
        if let (Some(a), Some(comparison)) = (&mut self.python_a, &mut self.comparison) {
            if let Some(same) = a.same.poll() {
                comparison.same = same;
                changed = true;
            }
            if let Some(own) = a.own.poll() {
                comparison.own = Some(own);
                changed = true;
            }
        }
        changed
    }

    /// True while a Python host has calls of the live episode or of A's to answer.
    pub fn is_scoring(&self) -> bool {
        self.python.as_ref().is_some_and(LivePython::is_scoring)
            || self
                .python_a
                .as_ref()
                .is_some_and(|a| a.same.is_scoring() || a.own.is_scoring())
    }

    /// Keep the training run while it is trained for what is in use; start one when the
    /// trained driver is chosen and none is; drop it for any other driver.
    fn update_training(&mut self, state: &State) {
        if state.driver.kind != DriverKind::Trained {
            self.training = None;
            return;
        }
        let key = TrainingKey::of(&self.track, state);
        if self.training.as_ref().is_some_and(|run| run.key == key) {
            return;
        }
        let sim = simulator(&self.track.track, state);
        let mut reference_state = state.clone();
        reference_state.driver.kind = DriverKind::PurePursuit;
        let reward_line = self.racing_line.paying_line(&self.track.track, state);
        let reference = simulate(
            &self.track.track,
            &reference_state,
            None,
            None,
            None,
            reward_line.clone(),
        );
        // The racing-line driver's lap under the design: the fast lap the lesson measures
        // the policy against.
        reference_state.driver.kind = DriverKind::RacingLine;
        let line_reference = match state.active_python() {
            Some(_) => None,
            None => self
                .racing_line
                .line_for(&self.track.track, &reference_state)
                .map(|line| {
                    simulate(
                        &self.track.track,
                        &reference_state,
                        None,
                        None,
                        Some(line),
                        reward_line.clone(),
                    )
                }),
        };
        let Ok(host) = crate::python::host_of(&state.reward(), reward_line) else {
            // The live episode shows why the file does not load.
            self.training = None;
            return;
        };
        self.training = Some(training::TrainingRun::new(
            key,
            &sim,
            host,
            (reference, line_reference),
            training::settings(&state.driver, sim.scenario().race_type()),
        ));
    }

    /// A's episodes (after B's episode or A changed).
    fn update_comparison(&mut self, inputs: Inputs<'_>) {
        let state = inputs.state;
        let policy = match state.driver.kind {
            DriverKind::LoadedPolicy => inputs.loaded_policy,
            _ => inputs.pinned_policy,
        };
        let own_mode = state.compare_mode == CompareMode::OwnTrajectories;
        match state.reward_a() {
            None => {
                self.comparison = None;
                self.python_a = None;
            }
            Some(RewardSource::Design(design_a)) => {
                self.python_a = None;
                let mut state_a = state.clone();
                state_a.design = (*design_a).clone();
                state_a.use_python = false;
                let reward_line = self.racing_line.paying_line(&self.track.track, &state_a);
                let own = own_mode.then(|| {
                    let line = self.racing_line.line_for(&self.track.track, &state_a);
                    simulate(
                        &self.track.track,
                        &state_a,
                        inputs.log,
                        policy,
                        line,
                        reward_line.clone(),
                    )
                });
                let mut engine = RewardEngine::with_line(*design_a, reward_line);
                self.comparison = Some(Comparison {
                    same: self.episode.rescored(&mut engine),
                    own,
                });
            }
            Some(RewardSource::Python(source_a)) => {
                let a = match self.python_a.take() {
                    Some(a) if a.same.source == source_a => a,
                    _ => PythonA {
                        same: LivePython::load(&source_a),
                        own: LivePython::load(&source_a),
                    },
                };
                let a = self.python_a.insert(a);
                // B's trajectory, its calls recorded for A.
                let mut recorder = crate::reward::host::Recorder::default();
                let recorded = self.episode.rescored(&mut recorder);
                let same = a.same.score(recorded, recorder);
                let own = own_mode.then(|| {
                    let mut state_a = state.clone();
                    state_a.python = Some(source_a.clone());
                    state_a.use_python = true;
                    let line = self.racing_line.line_for(&self.track.track, &state_a);
                    simulate_for_python(
                        &mut a.own,
                        &self.track.track,
                        &state_a,
                        inputs.log,
                        policy,
                        line,
                    )
                });
                self.comparison = Some(Comparison { same, own });
            }
        }
    }
}

/// The track in use, with what is derived from it (not persisted).
pub struct LoadedTrack {
    /// The built-in file stem, or the user's file name.
    pub id: String,
    pub name: String,
    pub description: String,
    pub is_builtin: bool,
    pub track: Track,
    pub curvature_per_m: Vec<f64>,
}

use crate::track::CURVATURE_WINDOW;

impl LoadedTrack {
    /// The track `state` describes, with its direction and waypoint switches applied.
    pub fn from_state(state: &State) -> Result<Self, String> {
        Self::from_state_with(state, None)
    }

    /// As [`Self::from_state`], with a drawn track already built (the editor has it: a drag
    /// then builds the track once, not twice).
    pub fn from_state_with(state: &State, drawn_track: Option<Track>) -> Result<Self, String> {
        let (id, name, description, is_builtin, track) = match &state.track {
            TrackSource::Builtin { stem } => {
                let entry = catalog::find(stem)
                    .ok_or_else(|| format!("there is no built-in track {stem:?}"))?;
                let track = entry
                    .load()
                    .map_err(|e| format!("{}.npy: {e}", entry.file_stem))?;
                (
                    entry.file_stem.to_owned(),
                    entry.display_name(),
                    entry.description.clone(),
                    true,
                    track,
                )
            }
            TrackSource::File { name, json } => {
                let named = track_file::load(name, json.as_bytes()).map_err(|e| e.to_string())?;
                (name.clone(), named.name, String::new(), false, named.track)
            }
            TrackSource::Drawn { drawn } => {
                let track = match drawn_track {
                    Some(track) => track,
                    None => drawn
                        .polylines()
                        .and_then(|lines| lines.into_track())
                        .map_err(|e| format!("the drawing: {e}"))?,
                };
                let file = drawing::file_name(&drawn.name);
                let name = track_file::name_or_stem(&file, &drawn.name);
                (file, name, String::new(), false, track)
            }
        };
        let track = if state.drop_duplicate_waypoints {
            track
                .without_duplicate_waypoints()
                .map_err(|e| format!("{id} without its duplicate waypoints: {e}"))?
        } else {
            track
        };
        let track = if state.reverse {
            track.reversed()
        } else {
            track
        };
        let curvature_per_m = track.curvature_per_waypoint(CURVATURE_WINDOW);
        Ok(Self {
            id,
            name,
            description,
            is_builtin,
            track,
            curvature_per_m,
        })
    }

    /// Counter-clockwise or clockwise, as driven.
    pub fn direction_label(&self) -> &'static str {
        self.track.direction_label()
    }
}

/// The live episode from the start line under the design's reward: the chosen driver, or the
/// loaded log's episode replayed and re-scored (as an episode of its own) — paid by `reward`.
pub fn simulate_with(
    track: &Track,
    state: &State,
    log: Option<&LoadedLog>,
    policy: Option<&crate::policy::Policy>,
    line: Option<&RacingLine>,
    reward: &mut dyn crate::reward::RewardFunction,
) -> Episode {
    let settings = &state.driver;
    let replay = log
        .filter(|_| settings.kind == DriverKind::Replay)
        .and_then(|log| {
            let last = log.episode_count().checked_sub(1)?;
            log.episode_rows(settings.replay_episode.min(last))
        });
    let policy = policy.filter(|_| {
        matches!(
            settings.kind,
            DriverKind::Trained | DriverKind::LoadedPolicy
        )
    });
    let source = match (replay, policy) {
        (Some(rows), _) => EpisodeSource::Replay(rows),
        (None, Some(policy)) => EpisodeSource::Policy(policy),
        (None, None) => EpisodeSource::Drive(settings.spec(), line),
    };
    source.run(&simulator(track, state), reward)
}

/// The live episode paid by the design, its line terms against `reward_line` (see
/// [`simulate_with`]).
pub fn simulate(
    track: &Track,
    state: &State,
    log: Option<&LoadedLog>,
    policy: Option<&crate::policy::Policy>,
    line: Option<&RacingLine>,
    reward_line: Option<Arc<LineTable>>,
) -> Episode {
    let mut engine = RewardEngine::with_line(state.design.clone(), reward_line);
    simulate_with(track, state, log, policy, line, &mut engine)
}

/// The live episode for a Python reward: driven with a recorder, its calls sent to `python`
/// (paid at once natively, later in the browser). The greedy driver is refused: it looks ahead
/// with copies of the reward's state, which a module's is not.
fn simulate_for_python(
    python: &mut LivePython,
    track: &Track,
    state: &State,
    log: Option<&LoadedLog>,
    policy: Option<&crate::policy::Policy>,
    line: Option<&RacingLine>,
) -> Episode {
    if state.driver.kind == DriverKind::Greedy {
        return greedy_refused(python.source.short_name());
    }
    let mut recorder = crate::reward::host::Recorder::default();
    let recorded = simulate_with(track, state, log, policy, line, &mut recorder);
    python.score(recorded, recorder)
}

/// What stands for the episode when the greedy driver is asked to drive for `name`.
fn greedy_refused(name: &str) -> Episode {
    Episode {
        status: crate::sim::Status::RewardError,
        failure: Some(crate::reward::RewardFailure::new(
            crate::reward::FailureKind::Runtime,
            format!(
                "the greedy driver looks ahead with copies of the reward's state, and the state \
                 of {name} (a Python module) cannot be copied: choose another driver"
            ),
        )),
        ..Episode::default()
    }
}

/// The simulator of the live episode: the track in use, its direction, the action space, and
/// the race's boxes and bots.
pub fn simulator<'t>(track: &'t Track, state: &State) -> Simulator<'t> {
    let mut sim = Simulator::new(track);
    sim.is_reversed = state.reverse;
    sim.action_space = state.action_space.clone();
    let scenario = state.race.scenario();
    sim.obstacles = scenario.obstacles;
    sim.bots = scenario.bots;
    sim
}

/// What a training run is trained for: a change of any of these starts a new run.
#[derive(Clone, Debug, PartialEq)]
pub struct TrainingKey {
    track_id: String,
    /// The track's geometry, not only its name: a drawing keeps its name while it is edited.
    geometry: u64,
    reverse: bool,
    drop_duplicate_waypoints: bool,
    reward: crate::reward::RewardSource,
    action_space: ActionSpace,
    race: crate::deepracer::objects::Race,
    algorithm: Algorithm,
    /// PPO's; none for CEM (they do not enter it).
    hyperparameters: Option<Hyperparameters>,
}

impl TrainingKey {
    pub fn of(track: &LoadedTrack, state: &State) -> Self {
        Self {
            track_id: track.id.clone(),
            geometry: track.track.geometry_digest(),
            reverse: state.reverse,
            drop_duplicate_waypoints: state.drop_duplicate_waypoints,
            reward: state.reward(),
            action_space: state.action_space.clone(),
            race: state.race.clone(),
            algorithm: state.driver.algorithm,
            hyperparameters: (state.driver.algorithm == Algorithm::Ppo)
                .then(|| state.driver.hyperparameters.clone()),
        }
    }
}
