//! The reward arguments: a design (`--preset`, `--design`, `--random-design`) or, where a
//! command runs a reward, a user's own `--python FILE`; and how a reward's failure is printed.

use std::path::{Path, PathBuf};
use std::rc::Rc;

use crate::python::native::{PythonOptions, PythonProgram};
use crate::reward::{Design, PythonSource, RewardFailure, RewardProgram, presets};

/// The design arguments, shared by [`DesignArg`] and [`RewardArg`]: exactly one of the group
/// `reward`, which [`RewardArg`]'s `--python` joins.
#[derive(Debug, clap::Args)]
#[group(id = "reward", required = true, multiple = false)]
pub struct DesignFields {
    /// A built-in preset (`reward-studio presets` lists them).
    #[arg(long)]
    preset: Option<String>,
    /// A design JSON file (version 1).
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
}

/// A reward that is loaded and ready to start runs.
pub struct LoadedReward {
    /// The design's name or the file's path.
    pub name: String,
    pub program: Rc<dyn RewardProgram>,
    /// The Python file's path, for messages.
    pub python_file: Option<String>,
}

impl RewardArg {
    /// The design, or the Python file loaded once in a python3 worker; errors name the preset
    /// or the file (a file that does not load, with its traceback).
    pub fn load(&self) -> Result<LoadedReward, String> {
        match &self.python {
            Some(path) => load_python(path),
            None => {
                let design = self.design.load()?;
                Ok(LoadedReward {
                    name: design.name.clone(),
                    program: Rc::new(design),
                    python_file: None,
                })
            }
        }
    }
}

/// A Python reward file, loaded in a python3 worker that echoes its prints to standard error.
pub fn load_python(path: &Path) -> Result<LoadedReward, String> {
    let name = path.display().to_string();
    let code = std::fs::read_to_string(path).map_err(|e| format!("{name}: {e}"))?;
    let options = PythonOptions {
        echo_output: true,
        ..PythonOptions::default()
    };
    let program = PythonProgram::load(PythonSource::new(name.clone(), code), &options)
        .map_err(|failure| describe_failure(&name, &failure))?;
    Ok(LoadedReward {
        name: name.clone(),
        program: Rc::new(program),
        python_file: Some(name),
    })
}

/// A preset or design file by name, else a Python file when the name ends in `.py` (what
/// `experiment --designs` takes).
pub fn load_named(name: &str) -> Result<LoadedReward, String> {
    if let Some(design) = presets::preset(name) {
        return Ok(LoadedReward {
            name: name.to_owned(),
            program: Rc::new(design),
            python_file: None,
        });
    }
    if name.ends_with(".py") {
        let mut loaded = load_python(Path::new(name))?;
        loaded.name = name.to_owned();
        return Ok(loaded);
    }
    let text = std::fs::read_to_string(name)
        .map_err(|e| format!("{name}: not a preset and not a readable design file ({e})"))?;
    let design = Design::from_json(name, &text).map_err(|e| e.to_string())?;
    Ok(LoadedReward {
        name: name.to_owned(),
        program: Rc::new(design),
        python_file: None,
    })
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
