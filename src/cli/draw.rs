//! `reward-studio draw`: a track through control points, as the editor draws it.

use std::io::Write;
use std::path::PathBuf;

/// The arguments of `reward-studio draw`.
#[derive(Debug, clap::Args)]
pub struct DrawArgs {
    /// A control point `X,Y` or `X,Y,WIDTH` in metres; three or more, in driving order (the
    /// first is the start line).
    #[arg(
        long = "point",
        required = true,
        value_name = "X,Y[,W]",
        allow_hyphen_values = true
    )]
    pub points: Vec<String>,
    /// Road width border to border where a point sets none (m).
    #[arg(long, default_value_t = 0.76)]
    pub width: f64,
    /// Waypoint spacing along the centre line (m).
    #[arg(long, default_value_t = 0.15)]
    pub spacing: f64,
    #[arg(long, default_value = "My track")]
    pub name: String,
    /// The speed of the tight-turn check (m/s).
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// The file to write (`.npy` or `.json`).
    #[arg(long)]
    pub out: PathBuf,
}

/// `reward-studio draw`.
pub fn run(args: &DrawArgs, out: &mut dyn Write) -> Result<(), String> {
    let DrawArgs {
        points,
        width,
        spacing,
        name,
        speed,
        out: path,
    } = args;
    let mut drawn = crate::track::drawn::DrawnTrack {
        name: name.clone(),
        width_m: *width,
        spacing_m: *spacing,
        ..Default::default()
    };
    for (i, text) in points.iter().enumerate() {
        let values: Result<Vec<f64>, _> = text.split(',').map(|v| v.trim().parse()).collect();
        match values.as_deref() {
            Ok([x, y]) => drawn.push(*x, *y),
            Ok([x, y, w]) => {
                drawn.push(*x, *y);
                drawn.controls[i].width_m = Some(*w);
            }
            _ => {
                return Err(format!(
                    "--point {text:?}: expected X,Y or X,Y,WIDTH in metres"
                ));
            }
        }
    }
    let checked = drawn.polylines().map_err(|e| e.to_string())?.checked(
        crate::sim::car::CarModel::default().max_curvature_per_m(*speed),
        *speed,
    );
    let track = checked.track.map_err(|e| format!("not drivable: {e}"))?;
    let warnings = checked.warnings;
    for warning in &warnings {
        eprintln!("warning: {warning}");
    }
    let is_json = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    let bytes = if is_json {
        crate::track::file::to_json(name, &track).into_bytes()
    } else {
        crate::track::file::to_npy(&track)
    };
    std::fs::write(path, bytes).map_err(|e| format!("{}: {e}", path.display()))?;
    writeln!(
        out,
        "wrote {}: {}, {} warning(s)",
        path.display(),
        track.summary(),
        warnings.len()
    )
    .map_err(|e| format!("could not write: {e}"))
}
