//! What the subcommands read and write alike: a track argument, an action space, a log, a
//! trace's lines and the episode summaries.

use std::io::Write;
use std::path::Path;

use crate::deepracer::action_space::ModelMetadata;
use crate::deepracer::simtrace::parse_log;
use crate::reward::Term;
use crate::track::Track;
use crate::track::catalog;

/// A built-in track by id, or a route file by path. Errors name the file.
pub fn load_track_arg(arg: &str) -> Result<Track, String> {
    if let Some(entry) = catalog::find(arg) {
        return entry.load().map_err(|e| format!("{arg}: {e}"));
    }
    let path = Path::new(arg);
    if !path.exists() {
        return Err(format!(
            "{arg}: no built-in track has this id and no such file exists \
             (`reward-studio tracks` lists the ids)"
        ));
    }
    let bytes = std::fs::read(path).map_err(|e| format!("{arg}: {e}"))?;
    // A route file or our JSON track (a drawn one); the error names the file.
    crate::track::file::load(arg, &bytes)
        .map(|named| named.track)
        .map_err(|e| e.to_string())
}

/// The action space of a `model_metadata.json`; errors name the file.
pub(crate) fn read_action_space(
    path: &Path,
) -> Result<crate::deepracer::action_space::ActionSpace, String> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| format!("{name}: {e}"))?;
    Ok(ModelMetadata::from_json(&name, &text)
        .map_err(|e| e.to_string())?
        .action_space)
}

pub(super) fn read_log(path: &Path) -> Result<crate::deepracer::simtrace::Log, String> {
    let name = path.display();
    let text = std::fs::read_to_string(path).map_err(|e| format!("{name}: {e}"))?;
    let log = parse_log(&text).map_err(|e| format!("{name}: {e}"))?;
    for skipped in &log.skipped {
        eprintln!("reward-studio: {name}: {skipped} (skipped)");
    }
    Ok(log)
}

/// A track argument's official name when it is a built-in id.
pub(super) fn display_name(track_arg: &str) -> String {
    catalog::find(track_arg).map_or_else(|| track_arg.to_owned(), |e| e.display_name())
}

/// Episode summaries on standard error (the trace may be on standard output).
pub(super) fn print_summaries(episodes: &[crate::sim::Episode], json: bool) {
    if !json {
        eprintln!(
            "{:>3} {:>5} {:<13} {:>5} {:>7} {:>7} {:>9} {:>8} {:>7} {:>11} {:>7}",
            "ep",
            "start",
            "status",
            "steps",
            "lap s",
            "prog %",
            "|Δsteer|°",
            "xtrack m",
            "speed",
            "reward",
            "crashes"
        );
    }
    for (i, episode) in episodes.iter().enumerate() {
        let m = episode.metrics();
        if json {
            let line = serde_json::json!({
                "episode": i,
                "start_fraction": episode.start_fraction,
                "metrics": m,
            });
            eprintln!("{line}");
        } else {
            let lap = m
                .lap_time_secs
                .map_or_else(|| "-".to_owned(), |t| format!("{t:.2}"));
            eprintln!(
                "{i:>3} {:>5.2} {:<13} {:>5} {lap:>7} {:>7.1} {:>9.2} {:>8.3} {:>7.2} {:>11.3} {:>7}",
                episode.start_fraction,
                m.status.label(),
                m.steps,
                m.completion_pct,
                m.mean_abs_steering_change_deg,
                m.cross_track_rms_m,
                m.mean_speed_mps,
                m.total_reward,
                m.crashes
            );
        }
    }
}

/// One step of a trace as a JSON line: the params, the reward (0.0 where the reward function
/// is not called), each enabled term's contribution, the full breakdown, episode and status.
pub(super) fn trace_line(
    params: &crate::deepracer::params::Params,
    breakdown: Option<&crate::reward::Breakdown>,
    episode: i64,
    status: &str,
    extra: Option<(&str, serde_json::Value)>,
) -> serde_json::Value {
    let components: serde_json::Map<String, serde_json::Value> = breakdown
        .map(|b| {
            Term::ALL
                .iter()
                .filter(|t| b.term(**t).enabled)
                .map(|t| (t.key().to_owned(), b.term(*t).contribution.into()))
                .collect()
        })
        .unwrap_or_default();
    let mut line = serde_json::json!({
        "params": params,
        "reward": breakdown.map_or(0.0, |b| b.total),
        "components": components,
        "breakdown": breakdown,
        "episode": episode,
        "status": status,
    });
    if let Some((key, value)) = extra {
        line[key] = value;
    }
    line
}

/// Standard output or a file, with write errors that name the file.
pub(super) struct Output<'a> {
    name: String,
    writer: Box<dyn Write + 'a>,
}

impl<'a> Output<'a> {
    pub(super) fn open(path: &Path, stdout: &'a mut dyn Write) -> Result<Self, String> {
        let name = path.display().to_string();
        let writer: Box<dyn Write + 'a> = if path == Path::new("-") {
            Box::new(stdout)
        } else {
            Box::new(std::io::BufWriter::new(
                std::fs::File::create(path).map_err(|e| format!("{name}: {e}"))?,
            ))
        };
        Ok(Self { name, writer })
    }

    pub(super) fn line(&mut self, value: &serde_json::Value) -> Result<(), String> {
        writeln!(self.writer, "{value}").map_err(|e| format!("{}: {e}", self.name))
    }

    pub(super) fn finish(mut self) -> Result<(), String> {
        self.writer
            .flush()
            .map_err(|e| format!("{}: {e}", self.name))
    }
}
