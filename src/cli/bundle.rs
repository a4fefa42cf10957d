//! `reward-studio bundle`: a training handed to DeepRacer for Cloud (an experiment folder) or
//! DeepRacer-on-AWS (the `CreateModel` request and its files), as a folder or a `.zip`.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::inputs::read_action_space;
use super::reward::RewardArg;
use super::scenario::ScenarioArgs;
use super::train::HyperparameterArgs;
use crate::deepracer::action_space::ActionSpace;
use crate::export::bundle::{Bundle, BundleRequest, Camera, Sensors, Target, bundle, name_of};
use crate::track::catalog;

value_enum!(Target { Drfc => "drfc", Droa => "droa" });
value_enum!(Camera { FrontFacing => "front", Stereo => "stereo" });

/// The arguments of `reward-studio bundle`.
#[derive(Debug, clap::Args)]
pub struct BundleArgs {
    /// Who trains: drfc (DeepRacer for Cloud) or droa (DeepRacer-on-AWS).
    #[arg(long = "for", value_enum)]
    pub target: Target,
    /// A built-in track id (`reward-studio tracks`): the targets train on their own worlds only.
    #[arg(long)]
    pub track: String,
    /// Train against the route file's direction.
    #[arg(long)]
    pub reverse: bool,
    #[command(flatten)]
    pub reward: RewardArg,
    /// A `model_metadata.json` with the action space (default: continuous 0.5–1 m/s, ±30°).
    #[arg(long)]
    pub action_space: Option<PathBuf>,
    /// The camera: front (one front-facing camera) or stereo.
    #[arg(long, value_enum, default_value_t = Camera::FrontFacing)]
    pub camera: Camera,
    /// Add a LiDAR.
    #[arg(long)]
    pub lidar: bool,
    #[command(flatten)]
    pub ppo: HyperparameterArgs,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// DeepRacer for Cloud's RoboMaker workers (DR_WORKERS).
    #[arg(long, default_value_t = 1)]
    pub workers: usize,
    /// Training time in minutes (DeepRacer-on-AWS's maxTimeInMinutes; for DRfC, when to stop).
    #[arg(long, default_value_t = 60)]
    pub minutes: u32,
    /// The experiment's or model's name (letters, digits, hyphens; default: the reward and the
    /// track).
    #[arg(long)]
    pub name: Option<String>,
    /// Where to write: a folder, or a file ending in `.zip` (default: a folder named after the
    /// bundle).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the values and warnings as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: &BundleArgs, out: &mut dyn Write) -> Result<(), String> {
    let entry = catalog::find(&args.track).ok_or_else(|| {
        format!(
            "{}: not a built-in track; DeepRacer for Cloud and DeepRacer-on-AWS train on their \
             own tracks only (`reward-studio tracks` lists them)",
            args.track
        )
    })?;
    let track = entry.load().map_err(|e| format!("{}: {e}", args.track))?;
    let action_space = match &args.action_space {
        Some(path) => read_action_space(path)?,
        None => ActionSpace::default(),
    };
    let (reward, reward_origin) =
        args.reward
            .python_code(&track, &args.track, args.reverse, &action_space)?;
    let name = args.name.clone().unwrap_or_else(|| {
        let origin = reward_origin
            .trim_start_matches("the ")
            .trim_end_matches(" preset")
            .trim_end_matches(".py");
        name_of(&[origin, entry.file_stem])
    });
    let request = BundleRequest {
        target: args.target,
        name,
        track: entry,
        reversed: args.reverse,
        reward,
        reward_origin,
        action_space,
        sensors: Sensors {
            camera: args.camera,
            lidar: args.lidar,
        },
        hyperparameters: args.ppo.hyperparameters()?,
        scenario: args.scenario.scenario(0)?,
        workers: args.workers,
        minutes: args.minutes,
    };
    let bundle = bundle(&request).map_err(|e| e.to_string())?;
    check_reward(&request.reward, request.track.file_stem, bundle.target)?;
    let out_path = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(&bundle.name));
    write_bundle(&bundle, &out_path)?;
    report(&bundle, args.json, out)
}

/// The validator's checks on the bundle's reward `code` (`export --check`, its test inputs on
/// the built-in track `track`) in a python3 of their own, reported on standard error:
/// DeepRacer-on-AWS refuses a file that fails them.
fn check_reward(code: &str, track: &str, target: Target) -> Result<(), String> {
    let folder = std::env::temp_dir().join(format!("reward-studio-bundle-{}", std::process::id()));
    std::fs::create_dir_all(&folder).map_err(|e| format!("{}: {e}", folder.display()))?;
    let file = folder.join("reward_function.py");
    std::fs::write(&file, code).map_err(|e| format!("{}: {e}", file.display()))?;
    let mut report = Vec::new();
    let checked = super::export::check_file(&file, track, &mut report);
    let _ = std::fs::remove_dir_all(&folder);
    for line in String::from_utf8_lossy(&report).lines() {
        eprintln!("reward-studio: check: {line}");
    }
    match (checked, target) {
        (Ok(()), _) => Ok(()),
        (Err(e), Target::Droa) => Err(format!(
            "the reward function fails DeepRacer's validator ({e}): DeepRacer-on-AWS would \
             refuse it; `reward-studio fix` rewrites what a tool can"
        )),
        (Err(e), Target::Drfc) => {
            eprintln!(
                "reward-studio: warning: the reward function fails DeepRacer's validator ({e}); \
                 DeepRacer for Cloud runs it as it is"
            );
            Ok(())
        }
    }
}

/// The bundle as a folder at `path`, or a `.zip` there when its name ends so.
fn write_bundle(bundle: &Bundle, path: &Path) -> Result<(), String> {
    let shown = path.display();
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("zip"))
    {
        let bytes = bundle.zip()?;
        std::fs::write(path, bytes).map_err(|e| format!("{shown}: {e}"))?;
    } else {
        for file in &bundle.files {
            let target = path.join(file.path);
            if let Some(parent) = target.parent() {
                std::fs::create_dir_all(parent)
                    .map_err(|e| format!("{}: {e}", parent.display()))?;
            }
            std::fs::write(&target, &file.text)
                .map_err(|e| format!("{}: {e}", target.display()))?;
        }
    }
    eprintln!(
        "reward-studio: wrote {shown} ({} for {})",
        bundle.name,
        bundle.target.label()
    );
    Ok(())
}

/// The values and the warnings: a table, or JSON.
fn report(bundle: &Bundle, json: bool, out: &mut dyn Write) -> Result<(), String> {
    let text = if json {
        let values: Vec<_> = bundle
            .values
            .iter()
            .map(|v| {
                serde_json::json!({ "file": v.file, "key": v.key, "value": v.value, "note": v.note })
            })
            .collect();
        let warnings: Vec<_> = bundle
            .warnings
            .iter()
            .map(|w| serde_json::json!({ "input": format!("{:?}", w.input), "text": w.text }))
            .collect();
        let files: Vec<_> = bundle.files.iter().map(|f| f.path).collect();
        let mut text = serde_json::to_string_pretty(&serde_json::json!({
            "target": bundle.target.label(),
            "name": bundle.name,
            "files": files,
            "values": values,
            "warnings": warnings,
        }))
        .map_err(|e| format!("the bundle as JSON: {e}"))?;
        text.push('\n');
        text
    } else {
        let mut text = String::new();
        for v in &bundle.values {
            text.push_str(&format!("{:<34} {:<44} {}\n", v.file, v.key, v.value));
        }
        for w in &bundle.warnings {
            text.push_str(&format!("warning ({:?}): {}\n", w.input, w.text));
        }
        text
    };
    out.write_all(text.as_bytes())
        .map_err(|e| format!("could not write: {e}"))
}
