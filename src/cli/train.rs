//! `reward-studio train`, `evaluate` and `experiment`.

use std::io::Write;
use std::time::Instant;

use super::{CliCommand, load_track_arg, print_summaries, read_action_space};
use crate::policy::Policy;
use crate::reward::presets;
use crate::simulator::Simulator;
use crate::train::{TrainSettings, Trainer};

pub fn train(command: &CliCommand, out: &mut dyn Write) -> Result<(), String> {
    let CliCommand::Train {
        track,
        design,
        algo: _,
        seconds,
        iterations,
        hidden,
        action_space,
        max_steps,
        seed,
        out: out_path,
    } = command
    else {
        unreachable!("train is called with its own command")
    };
    let track = load_track_arg(track)?;
    let design = design.load()?;
    let hidden: Vec<usize> = hidden
        .split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|s| {
            s.trim()
                .parse()
                .map_err(|_| format!("--hidden: {s:?} is not a layer size"))
        })
        .collect::<Result<_, _>>()?;
    let mut sim = Simulator::new(&track);
    if let Some(path) = action_space {
        sim.action_space = read_action_space(path)?;
    }
    let settings = TrainSettings {
        max_steps: *max_steps,
        hidden,
        seed: *seed,
        ..TrainSettings::default()
    };
    let mut trainer = Trainer::new(&sim, design, settings);
    let started = Instant::now();
    eprintln!(
        "{:>4} {:>12} {:>12} {:>7} {:>5} {:>7} {:>9} {:>7}",
        "iter", "mean return", "best return", "prog %", "laps", "lap s", "steps", "secs"
    );
    for _ in 0..*iterations {
        let it = trainer.iterate(&sim);
        let lap = it
            .lap_time_secs
            .map_or_else(|| "-".to_owned(), |t| format!("{t:.2}"));
        eprintln!(
            "{:>4} {:>12.3} {:>12.3} {:>7.1} {:>2}/{:<2} {lap:>7} {:>9} {:>7.2}",
            it.index,
            it.mean_return,
            it.best_return,
            it.completion_pct,
            it.laps,
            trainer.settings().starts,
            it.steps,
            started.elapsed().as_secs_f64()
        );
        if started.elapsed().as_secs_f64() >= *seconds {
            break;
        }
    }
    let name = out_path.display().to_string();
    std::fs::write(out_path, trainer.policy().to_json()).map_err(|e| format!("{name}: {e}"))?;
    writeln!(out, "reward-studio: wrote {name}").map_err(|e| format!("could not write: {e}"))
}

pub fn evaluate(command: &CliCommand, _out: &mut dyn Write) -> Result<(), String> {
    let CliCommand::Evaluate {
        track,
        policy,
        episodes,
        preset,
        max_steps,
        json,
    } = command
    else {
        unreachable!("evaluate is called with its own command")
    };
    let track = load_track_arg(track)?;
    let name = policy.display().to_string();
    let text = std::fs::read_to_string(policy).map_err(|e| format!("{name}: {e}"))?;
    let policy = Policy::from_json(&name, &text).map_err(|e| e.to_string())?;
    let design = presets::preset(preset).ok_or_else(|| format!("unknown preset {preset:?}"))?;
    let mut sim = Simulator::new(&track);
    sim.action_space = policy.action_head.clone();
    sim.max_steps = *max_steps;
    let runs = crate::experiment::evaluate(&sim, &policy, &design, (*episodes).max(1));
    print_summaries(&runs, *json);
    Ok(())
}

pub fn experiment(command: &CliCommand, out: &mut dyn Write) -> Result<(), String> {
    use crate::experiment::{Run, mean_and_spread, run};
    let CliCommand::Experiment {
        track,
        designs,
        seeds,
        algo: _,
        iterations,
        csv,
    } = command
    else {
        unreachable!("experiment is called with its own command")
    };
    let track_name = track.clone();
    let track = load_track_arg(track)?;
    let sim = Simulator::new(&track);
    let mut loaded = Vec::new();
    for name in designs {
        let design = match presets::preset(name) {
            Some(d) => d,
            None => {
                let text = std::fs::read_to_string(name).map_err(|e| {
                    format!("{name}: not a preset and not a readable design file ({e})")
                })?;
                crate::reward::Design::from_json(name, &text).map_err(|e| e.to_string())?
            }
        };
        loaded.push((name.clone(), design));
    }
    let started = Instant::now();
    let mut runs: Vec<Run> = Vec::new();
    for (name, design) in &loaded {
        for seed in 0..*seeds {
            let r = run(&sim, name, design, seed, *iterations);
            eprintln!(
                "{name} seed {seed}: completion {:.0} %, lap {}, {:.1} s elapsed",
                r.completion_rate * 100.0,
                r.lap_time_secs
                    .map_or_else(|| "-".to_owned(), |t| format!("{t:.2} s")),
                started.elapsed().as_secs_f64()
            );
            runs.push(r);
        }
    }
    let w = |e: std::io::Error| format!("could not write: {e}");
    writeln!(
        out,
        "track {track_name}: {seeds} seeds per design, {iterations} CEM iterations, evaluated \
         from {} round-robin starts (mean ± sample sd over seeds)",
        crate::experiment::EVALUATION_STARTS
    )
    .map_err(w)?;
    writeln!(
        out,
        "{:<18} {:>14} {:>16} {:>14} {:>18} {:>16}",
        "design", "completion %", "lap s", "|Δsteer| °", "steer rate °/s", "xtrack m"
    )
    .map_err(w)?;
    let cell = |values: Vec<f64>, scale: f64, digits: usize| match mean_and_spread(&values) {
        Some((m, s)) => format!("{:.digits$} ± {:.digits$}", m * scale, s * scale),
        None => "-".to_owned(),
    };
    for (name, _) in &loaded {
        let mine: Vec<&Run> = runs.iter().filter(|r| &r.design == name).collect();
        let of = |f: &dyn Fn(&Run) -> Option<f64>| {
            mine.iter().filter_map(|r| f(r)).collect::<Vec<f64>>()
        };
        writeln!(
            out,
            "{:<18} {:>14} {:>16} {:>14} {:>18} {:>16}",
            name,
            cell(of(&|r| Some(r.completion_rate)), 100.0, 1),
            cell(of(&|r| r.lap_time_secs), 1.0, 2),
            cell(of(&|r| Some(r.mean_abs_steering_change_deg)), 1.0, 3),
            cell(of(&|r| Some(r.steering_rate_rms_degps)), 1.0, 2),
            cell(of(&|r| Some(r.cross_track_rms_m)), 1.0, 4),
        )
        .map_err(w)?;
    }
    if let Some(path) = csv {
        let mut text = String::from(
            "design,seed,completion_rate,lap_time_secs,mean_abs_steering_change_deg,\
             steering_rate_rms_degps,cross_track_rms_m,training_steps\n",
        );
        for r in &runs {
            text.push_str(&format!(
                "{},{},{},{},{},{},{},{}\n",
                r.design,
                r.seed,
                r.completion_rate,
                r.lap_time_secs.map_or_else(String::new, |t| t.to_string()),
                r.mean_abs_steering_change_deg,
                r.steering_rate_rms_degps,
                r.cross_track_rms_m,
                r.training_steps
            ));
        }
        std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    Ok(())
}
