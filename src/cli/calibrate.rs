//! `reward-studio calibrate`: fit the car model to a real log.

use std::io::Write;
use std::path::PathBuf;

use crate::cli::inputs::read_log;

/// The arguments of `reward-studio calibrate`.
#[derive(Debug, clap::Args)]
pub struct CalibrateArgs {
    /// The log to fit (the README uses the console evaluation CSV).
    #[arg(long)]
    pub log: PathBuf,
    /// Further logs to report the fitted model on.
    #[arg(long)]
    pub check: Vec<PathBuf>,
    /// The most objective evaluations of the search.
    #[arg(long, default_value_t = 600)]
    pub evaluations: usize,
}

/// `reward-studio calibrate`: the fit and the held-out logs' errors, as JSON.
pub fn run(args: &CalibrateArgs, out: &mut dyn Write) -> Result<(), String> {
    let (log_path, check, evaluations) = (&args.log, &args.check, args.evaluations);
    use crate::sim::calibration::{
        HORIZON_STEPS, error_stats, fit, kinematic_model, prediction_errors, windows_from_log,
    };
    let windows = windows_from_log(&read_log(log_path)?.rows, HORIZON_STEPS);
    if windows.is_empty() {
        return Err(format!(
            "{}: no stretch of {HORIZON_STEPS} plain steps to fit on",
            log_path.display()
        ));
    }
    let result = fit(&windows, &crate::sim::calibration::fit_start(), evaluations);
    let mut report = vec![serde_json::json!({
        "log": log_path.display().to_string(),
        "role": "fit",
        "kinematic": result.before,
        "fitted": result.after,
        "default_model": error_stats(&prediction_errors(&crate::sim::car::CarModel::default(), &windows)),
    })];
    for path in check {
        let windows = windows_from_log(&read_log(path)?.rows, HORIZON_STEPS);
        report.push(serde_json::json!({
            "log": path.display().to_string(),
            "role": "held out",
            "kinematic": error_stats(&prediction_errors(&kinematic_model(), &windows)),
            "fitted": error_stats(&prediction_errors(&result.model, &windows)),
            "default_model": error_stats(&prediction_errors(&crate::sim::car::CarModel::default(), &windows)),
        }));
    }
    let text = serde_json::to_string_pretty(&serde_json::json!({
        "horizon_steps": HORIZON_STEPS,
        "evaluations": result.evaluations,
        "model": result.model,
        "logs": report,
    }))
    .expect("plain data serialises");
    writeln!(out, "{text}").map_err(|e| format!("could not write: {e}"))
}
