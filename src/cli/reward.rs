//! The reward arguments: a design (`--preset`, `--design`, `--random-design`) or, where a
//! command runs a reward, a user's own `--python FILE`; and how a reward's failure is printed.

use std::path::{Path, PathBuf};
use std::rc::Rc;

use std::sync::Arc;

use crate::python::native::{PythonOptions, PythonProgram};
use crate::raceline::CarLimits;
use crate::raceline::file::RacelineFile;
use crate::reward::DesignOnTrack;
use crate::reward::line::LineTable;
use crate::reward::{Design, PythonSource, RewardFailure, RewardProgram, presets};
use crate::sim::Simulator;

/// The design arguments, shared by [`DesignArg`] and [`RewardArg`]: exactly one of the group
/// `reward`, which [`RewardArg`]'s `--python` joins.
#[derive(Debug, clap::Args)]
#[group(id = "reward", required = true, multiple = false)]
pub struct DesignFields {
    /// A built-in preset (`reward-studio presets` lists them).
    #[arg(long)]
    preset: Option<String>,
    /// A design JSON file (version 1 or 2).
    #[arg(long)]
    design: Option<PathBuf>,
    /// A random valid design from this seed (for fuzzing).
    #[arg(long, value_name = "SEED")]
    random_design: Option<u64>,
}

impl DesignFields {
    fn load(&self) -> Result<Design, String> {
        load_design(
            self.preset.as_deref(),
            self.design.as_deref(),
            self.random_design,
        )
    }
}

/// A reward design: a built-in preset or a design JSON file.
#[derive(Debug, clap::Args)]
pub struct DesignArg {
    #[command(flatten)]
    fields: DesignFields,
}

impl DesignArg {
    /// The design, with errors naming the preset or the file.
    pub fn load(&self) -> Result<Design, String> {
        self.fields.load()
    }
}

/// A preset, a design file or a random design; errors name the preset or the file.
pub(super) fn load_design(
    preset: Option<&str>,
    file: Option<&Path>,
    random: Option<u64>,
) -> Result<Design, String> {
    match (preset, file, random) {
        (Some(name), _, _) => presets::preset(name).ok_or_else(|| {
            let names: Vec<&str> = presets::PRESETS.iter().map(|p| p.name).collect();
            format!(
                "unknown preset {name:?}; the presets are {}",
                names.join(", ")
            )
        }),
        (None, Some(path), _) => {
            let name = path.display().to_string();
            let text = std::fs::read_to_string(path).map_err(|e| format!("{name}: {e}"))?;
            Design::from_json(&name, &text).map_err(|e| e.to_string())
        }
        (None, None, Some(seed)) => Ok(Design::random(seed)),
        (None, None, None) => Err("give --preset NAME or --design FILE".to_owned()),
    }
}

/// The reward a run is paid by: a design, or a Python `reward_function.py`.
#[derive(Debug, clap::Args)]
pub struct RewardArg {
    #[command(flatten)]
    design: DesignFields,
    /// Your own `reward_function.py`, run by python3 as a DeepRacer worker runs it (one module
    /// per run, its globals kept between calls).
    #[arg(long, value_name = "FILE.py", group = "reward")]
    python: Option<PathBuf>,
    /// The racing line a design's line terms measure against, instead of the one found for the
    /// track: a `reward-studio raceline` .json, or an N×2 .npy or x,y .csv of points (their
    /// speeds found for the car, at the design's grip share).
    #[arg(long, value_name = "FILE", conflicts_with = "python")]
    raceline: Option<PathBuf>,
}

/// A reward that is loaded: a design, or a Python file ready to start runs.
pub struct LoadedReward {
    /// The design's name or the file's path.
    pub name: String,
    pub kind: LoadedKind,
}

/// What a [`LoadedReward`] is.
pub enum LoadedKind {
    /// A design (its runs need the track: its racing-line terms measure against its line),
    /// with `--raceline FILE` when given.
    Design {
        design: Box<Design>,
        line_file: Option<PathBuf>,
    },
    /// A Python file's program, and the file's path for messages.
    Python {
        program: Rc<dyn RewardProgram>,
        file: String,
    },
}

impl LoadedReward {
    /// A design by its name.
    pub(super) fn design(name: String, design: Design) -> Self {
        Self {
            name,
            kind: LoadedKind::Design {
                design: Box::new(design),
                line_file: None,
            },
        }
    }

    /// The design, when it is one.
    pub fn as_design(&self) -> Option<&Design> {
        match &self.kind {
            LoadedKind::Design { design, .. } => Some(design.as_ref()),
            LoadedKind::Python { .. } => None,
        }
    }

    /// The Python file's path, when it is one.
    pub fn python_file(&self) -> Option<&str> {
        match &self.kind {
            LoadedKind::Design { .. } => None,
            LoadedKind::Python { file, .. } => Some(file),
        }
    }

    /// This reward with another design (a sweep's variant), its racing-line file kept.
    pub fn with_design(&self, design: Design) -> Self {
        let line_file = match &self.kind {
            LoadedKind::Design { line_file, .. } => line_file.clone(),
            LoadedKind::Python { .. } => None,
        };
        Self {
            name: self.name.clone(),
            kind: LoadedKind::Design {
                design: Box::new(design),
                line_file,
            },
        }
    }

    /// A design bound to its racing line on `sim`'s track (when a line term is on: the
    /// `--raceline` file's, or the one found for the simulator's track, car and action space);
    /// `None` for a Python file.
    pub fn design_on_track(&self, sim: &Simulator<'_>) -> Result<Option<DesignOnTrack>, String> {
        match &self.kind {
            LoadedKind::Design { design, line_file } => {
                bind(design, line_file.as_deref(), sim).map(Some)
            }
            LoadedKind::Python { .. } => Ok(None),
        }
    }

    /// The program of runs on `sim`'s track: the design on its track
    /// ([`Self::design_on_track`]), or the Python file.
    pub fn program_for(&self, sim: &Simulator<'_>) -> Result<Rc<dyn RewardProgram>, String> {
        match &self.kind {
            LoadedKind::Python { program, .. } => Ok(program.clone()),
            LoadedKind::Design { design, line_file } => {
                Ok(Rc::new(bind(design, line_file.as_deref(), sim)?))
            }
        }
    }
}

/// `design` bound to its racing line on `sim`'s track: `line_file`'s, or the one found.
fn bind(
    design: &Design,
    line_file: Option<&Path>,
    sim: &Simulator<'_>,
) -> Result<DesignOnTrack, String> {
    let line = match design.uses_line() {
        false => None,
        true => Some(Arc::new(reward_line(
            design,
            Some(sim.track),
            &crate::drivers::racing_line::limits_of(sim),
            line_file,
        )?)),
    };
    Ok(DesignOnTrack {
        design: design.clone(),
        line,
    })
}

/// The racing line a design's line terms measure against: read from `file`, or found for
/// `track` as the design's `line` section says, under `limits`. Errors say which and why.
pub fn reward_line(
    design: &Design,
    track: Option<&crate::track::Track>,
    limits: &CarLimits,
    file: Option<&Path>,
) -> Result<LineTable, String> {
    let name = if design.name.is_empty() {
        "the design"
    } else {
        &design.name
    };
    match (file, track) {
        (Some(path), _) => {
            let file = path.display().to_string();
            let bytes = std::fs::read(path).map_err(|e| format!("{file}: {e}"))?;
            let limits = limits.at_grip_share(design.line.grip_share);
            let line = RacelineFile::read(&file, &bytes, &limits)?;
            LineTable::of_file(&line, &limits)
                .ok_or_else(|| format!("{file}: the line has no length"))
        }
        (None, Some(track)) => LineTable::for_track(track, &design.line, limits).map_err(|e| {
            format!(
                "{name}: its racing-line terms need the track's racing line, and none fits: {e}"
            )
        }),
        (None, None) => Err(format!(
            "{name}: its racing-line terms embed the line of one track: give --track T or \
             --raceline FILE"
        )),
    }
}

impl RewardArg {
    /// The reward as a `reward_function.py`, and what it is for people ("the paper preset",
    /// a file's name): a Python file as it is, or the design's export with its racing line
    /// found on `track` (`track_arg` names it) for `action_space`'s speeds.
    pub fn python_code(
        &self,
        track: &crate::track::Track,
        track_arg: &str,
        reverse: bool,
        action_space: &crate::deepracer::action_space::ActionSpace,
    ) -> Result<(String, String), String> {
        if let Some(path) = &self.python {
            let name = path.display().to_string();
            let code = std::fs::read_to_string(path).map_err(|e| format!("{name}: {e}"))?;
            let origin = path
                .file_name()
                .map_or_else(|| name.clone(), |f| f.to_string_lossy().into_owned());
            return Ok((code, origin));
        }
        let design = self.design.load()?;
        let origin = match (&self.design.preset, design.name.is_empty()) {
            (Some(preset), _) => format!("the {preset} preset"),
            (None, false) => format!("the design {}", design.name),
            (None, true) => "a design".to_owned(),
        };
        let code = super::export::design_python(
            &design,
            Some(track),
            Some(track_arg),
            reverse,
            action_space,
            self.raceline.as_deref(),
        )?;
        Ok((code, origin))
    }

    /// The design, or the Python file loaded once in a python3 worker; errors name the preset
    /// or the file (a file that does not load, with its traceback).
    pub fn load(&self) -> Result<LoadedReward, String> {
        match &self.python {
            Some(path) => load_python(path),
            None => {
                let design = self.design.load()?;
                Ok(LoadedReward {
                    name: design.name.clone(),
                    kind: LoadedKind::Design {
                        design: Box::new(design),
                        line_file: self.raceline.clone(),
                    },
                })
            }
        }
    }
}

/// A Python reward file, loaded in a python3 worker that echoes its prints to standard error.
pub fn load_python(path: &Path) -> Result<LoadedReward, String> {
    let name = path.display().to_string();
    let code = std::fs::read_to_string(path).map_err(|e| format!("{name}: {e}"))?;
    load_python_code(name, code)
}

/// Python code named `name` (a file's path, or where in a run it was found), loaded as
/// [`load_python`] loads a file.
pub fn load_python_code(name: String, code: String) -> Result<LoadedReward, String> {
    let options = PythonOptions {
        echo_output: true,
        ..PythonOptions::default()
    };
    let program = PythonProgram::load(PythonSource::new(name.clone(), code), &options)
        .map_err(|failure| describe_failure(&name, &failure))?;
    Ok(LoadedReward {
        name: name.clone(),
        kind: LoadedKind::Python {
            program: Rc::new(program),
            file: name,
        },
    })
}

/// A preset or design file by name, else a Python file when the name ends in `.py` (what
/// `experiment --designs` takes).
pub fn load_named(name: &str) -> Result<LoadedReward, String> {
    if let Some(design) = presets::preset(name) {
        return Ok(LoadedReward::design(name.to_owned(), design));
    }
    if name.ends_with(".py") {
        let mut loaded = load_python(Path::new(name))?;
        loaded.name = name.to_owned();
        return Ok(loaded);
    }
    let text = std::fs::read_to_string(name)
        .map_err(|e| format!("{name}: not a preset and not a readable design file ({e})"))?;
    let design = Design::from_json(name, &text).map_err(|e| e.to_string())?;
    Ok(LoadedReward::design(name.to_owned(), design))
}

/// A failure as the CLI prints it: the file, the step, the exception and its line, the
/// traceback, what the reward printed, and the params dict of the call.
pub fn describe_failure(file: &str, failure: &RewardFailure) -> String {
    let mut text = format!("{file}: {failure}");
    if !failure.traceback.is_empty() {
        text.push('\n');
        text.push_str(failure.traceback.trim_end());
    }
    if !failure.output.is_empty() {
        text.push_str("\nit printed:\n");
        text.push_str(failure.output.trim_end());
    }
    if let Some(params) = &failure.params {
        text.push_str("\nparams of that call: ");
        text.push_str(&serde_json::to_string(params).unwrap_or_default());
    }
    text
}
