//! [`Command`]: what the user asked for in a frame. Panels push commands; the app applies
//! them after the frame, in one place (`apply.rs`).

use crate::app::state::CompareMode;
use crate::app::state::TraceKind;
use crate::app::state::{ActionFitSettings, DriverSettings};
use crate::deepracer::action_space::ActionSpace;
use crate::reward::{Design, PythonSource};
use crate::track::drawn::DrawnTrack;

/// What the user asked for this frame; applied after the frame in one place.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    SelectTrack(String),
    /// A file's bytes (dropped or opened): a track (.npy or our JSON) or a design (JSON); one
    /// that fails to load leaves everything as it was and says why.
    LoadFile {
        file: String,
        bytes: Vec<u8>,
    },
    /// Files dropped or picked together: a run's files (logs, simtrace CSVs, archives and
    /// the JSON beside them) are read as one run, the others each as itself.
    LoadFiles(Vec<(String, Vec<u8>)>),
    /// Show (true) or hide the run window.
    SetShowRun(bool),
    /// Stop analysing the run (until the next change).
    CancelRunAnalysis,
    /// Train the preview as the loaded run was trained, and compare (the run window).
    ComparePreview,
    /// Stop that training.
    CancelPreview,
    /// The run's heatmap layer on the track view, or none.
    SetHeatmap(Option<crate::analysis::run::HeatLayer>),
    /// Show the browser's folder picker (a run as unpacked).
    OpenFolder,
    SetReverse(bool),
    SetDropDuplicateWaypoints(bool),
    /// A changed design (already within its ranges). `gesture`: the pointer is held down (a
    /// slider drag), so undo treats the changes until it is released as one.
    SetDesign {
        design: Box<Design>,
        gesture: bool,
    },
    Undo,
    Redo,
    /// Replace the design with a preset.
    SelectPreset(String),
    /// Make this Python file the reward (opened, dropped, pasted or edited and applied).
    SetPython(PythonSource),
    /// Ask the user whether to run a Python file from elsewhere (a run's `reward_function.py`):
    /// the prompt shows it; it runs only on yes.
    OfferPython(PythonSource),
    /// The user's answer to the Python file from elsewhere waiting for it: run it, or not.
    AnswerCodeOffer(bool),
    /// Bring back the Python file an accepted offer replaced.
    UndoCodeOffer,
    /// Pay the car by the Python file (true) or by the design (false); the file is kept.
    UsePython(bool),
    /// Ask for the validator's verdict on the Python panel's text.
    CheckPython,
    /// Ask for the fixer's rewrite of the Python panel's text (shown as a diff).
    FixPython,
    /// Apply the proposed fix (true) or dismiss it.
    AcceptFix(bool),
    SetDriver(DriverSettings),
    /// The race type and its boxes' and bots' settings (checked before use).
    SetRace(Box<crate::deepracer::objects::Race>),
    /// Place a box at this point of the road (the fraction of the lap it projects to, on the
    /// nearer lane), or with `remove` take away the box nearest it.
    BoxAt {
        point_m: glam::DVec2,
        remove: bool,
    },
    /// Move the box nearest `from_m` to the road at `to_m` (its fraction of the lap and
    /// nearer lane), as a drag on the track does.
    MoveBox {
        from_m: glam::DVec2,
        to_m: glam::DVec2,
    },
    /// Whether clicks on the track place and remove boxes.
    SetPlacingBoxes(bool),
    /// γ of the discounted return (PPO's `discount_factor`).
    SetDiscountFactor(f64),
    SetActionSpace(ActionSpace),
    /// How the action space is fitted to the racing line (kept until the fit is asked for).
    SetActionFit(ActionFitSettings),
    /// Fit the action space to the racing line's lap as these settings say, and use it.
    FitActionSpace(ActionFitSettings),
    SetShowExport(bool),
    SetTraces(Vec<TraceKind>),
    /// Offer a text as a file (a browser download; a file in the working folder natively).
    Download {
        file: String,
        text: String,
    },
    /// Offer bytes as a file (a `.zip`).
    DownloadBytes {
        file: String,
        bytes: Vec<u8>,
    },
    /// Show a plain message.
    Notify(String),
    /// Playback of the live episode.
    Play(bool),
    SeekStep(usize),
    StepBy(i64),
    Restart,
    SetPlaybackSpeed(f64),
    ToggleHelp,
    FitView,
    /// Draw the racing line on the track view (its lap beside the centre line's).
    ShowRacingLine(bool),
    DismissMessage,
    /// Show the browser's file picker.
    OpenFile,
    /// Stop reading the log being loaded (nothing changes).
    CancelLoad,
    /// Pause (true) or continue (false) the training of the trained-policy driver.
    PauseTraining(bool),
    /// Forget the trained policy and learn again.
    RestartTraining,
    /// Open (true) or close the track editor.
    SetEditing(bool),
    /// A changed drawing; `gesture` as for [`Command::SetDesign`]. A valid drawing becomes
    /// the track in use at once.
    SetDrawn {
        drawn: Box<DrawnTrack>,
        gesture: bool,
    },
    UndoDrawing,
    RedoDrawing,
    /// Show the whole drawing in the editor.
    FitEditorView,
    /// Offer the drawing as a file: our JSON track (`json`) or a DeepRacer `.npy`.
    SaveDrawing {
        npy: bool,
    },
    /// The most one archive or file may unpack to, in MiB.
    SetUnpackLimit(u64),
    /// Restore the state of a share link (a URL or its `#rs1.…` fragment).
    OpenLink(String),
    /// Put the share link of the current state on the clipboard (and in the address bar).
    CopyLink,
    /// Copy a link that also carries the "Train for real" window's settings and PPO's
    /// hyperparameters (opening it opens the window on the same bundle).
    CopyBundleLink,
    /// Pin the live design as A of a comparison (None: unpin).
    Pin(bool),
    SetCompareMode(CompareMode),
    SetTrailByDifference(bool),
    SetShowPaper(bool),
    /// The reward audit's window.
    SetShowAudit(bool),
    /// The "Train for real" window.
    SetShowBundle(bool),
    /// What the bundle writes beside the preview's own settings.
    SetBundle(crate::export::bundle::BundleSettings),
    /// The landscape layer and its speed and heading.
    SetLandscape(crate::app::state::LandscapeView),
    /// Play the audit's behaviour (its index in the battery) as the live episode.
    PlayBehaviour(usize),
}
