//! `reward-studio race`: the race the flags describe, in the keys a training target reads
//! (DeepRacer for Cloud's `run.env` lines, or DeepRacer-on-AWS's `CreateModel` race JSON).

use std::io::Write;

use crate::deepracer::objects::Scenario;
use crate::export::bundle::Target;
use crate::export::race_keys::{drfc_run_env, droa_race, run_env_text};

use super::scenario::ScenarioArgs;

#[derive(Debug, clap::Args)]
pub struct RaceArgs {
    /// Who trains: drfc (DeepRacer for Cloud: `run.env` lines) or droa (DeepRacer-on-AWS:
    /// `trainingConfig`'s `raceType` and `objectAvoidanceConfig`).
    #[arg(long = "for", value_enum)]
    pub target: Target,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
}

pub fn run(args: &RaceArgs, out: &mut dyn Write) -> Result<(), String> {
    let scenario: Scenario = args.scenario.scenario(0)?;
    let text = match args.target {
        Target::Drfc => run_env_text(&drfc_run_env(&scenario)),
        Target::Droa => {
            let race = droa_race(&scenario).map_err(|problems| {
                format!(
                    "DeepRacer-on-AWS cannot train this race:\n  {}",
                    problems.join("\n  ")
                )
            })?;
            for warning in &race.warnings {
                eprintln!("note: {warning}");
            }
            let mut text = serde_json::to_string_pretty(&race.json)
                .map_err(|e| format!("the race as JSON: {e}"))?;
            text.push('\n');
            text
        }
    };
    out.write_all(text.as_bytes())
        .map_err(|e| format!("could not write the race: {e}"))
}
