//! The official tracks of `tracks/`, for the catalog (`src/track/catalog.rs`). Writes two
//! files into `$OUT_DIR`, each sorted by file stem:
//!
//! - `track_files.rs`: `TRACK_FILES`, one `(file stem, centre-line length in metres, embedded
//!   bytes)` per route file. Natively every file is embedded; the web build embeds only the
//!   default track and fetches the others from the site's `tracks/` folder when first used,
//!   which keeps 0.83 MB (0.29 MB brotli) out of the first visit. The length lets a log be
//!   matched to its track before any file is fetched.
//! - `all_track_files.rs`: `ALL_TRACK_FILES`, every `(file stem, bytes)`, for the wasm tests,
//!   which hand them to the catalog as the page's downloads would.

use std::{env, fs, path::Path};

// The crate's own `.npy` reader (std only), so that the build reads route files as the app does.
#[path = "src/util/npy.rs"]
#[allow(dead_code)]
mod npy;

/// The track the web build embeds: the catalog's `DEFAULT_TRACK`, what a first visit shows.
const EMBEDDED_ON_THE_WEB: &str = "reinvent_base";

fn main() {
    let dir = Path::new(&env::var("CARGO_MANIFEST_DIR").unwrap()).join("tracks");
    println!("cargo::rerun-if-changed={}", dir.display());
    println!("cargo::rerun-if-changed=src/util/npy.rs");
    let web = env::var("CARGO_CFG_TARGET_ARCH").is_ok_and(|arch| arch == "wasm32");
    let mut stems: Vec<String> = fs::read_dir(&dir)
        .expect("tracks/ folder next to Cargo.toml")
        .filter_map(|entry| {
            let path = entry.ok()?.path();
            (path.extension()? == "npy").then(|| path.file_stem()?.to_str().map(str::to_owned))?
        })
        .collect();
    stems.sort();
    let mut files =
        String::from("pub(crate) static TRACK_FILES: &[(&str, f64, Option<&[u8]>)] = &[\n");
    let mut all = String::from("pub static ALL_TRACK_FILES: &[(&str, &[u8])] = &[\n");
    for stem in &stems {
        let path = dir.join(format!("{stem}.npy"));
        let bytes = fs::read(&path).unwrap();
        let length_m = centre_length_m(&bytes).unwrap_or_else(|why| panic!("{stem}.npy: {why}"));
        let include = format!("include_bytes!({:?})", path.display().to_string());
        let embedded = if !web || stem == EMBEDDED_ON_THE_WEB {
            format!("Some({include})")
        } else {
            "None".to_owned()
        };
        files.push_str(&format!(
            "    ({stem:?}, f64::from_bits({:#018x}), {embedded}),\n",
            length_m.to_bits()
        ));
        all.push_str(&format!("    ({stem:?}, {include}),\n"));
    }
    files.push_str("];\n");
    all.push_str("];\n");
    let out = Path::new(&env::var("OUT_DIR").unwrap()).to_owned();
    fs::write(out.join("track_files.rs"), files).unwrap();
    fs::write(out.join("all_track_files.rs"), all).unwrap();
}

/// The centre line's length of a route file (columns 0 and 1), summed as
/// `Entry::centre_length_m` documents: `sqrt(dx² + dy²)` per segment, in order, from 0. The
/// catalog's tests check it against the loaded track's, bit for bit.
fn centre_length_m(bytes: &[u8]) -> Result<f64, String> {
    let m = npy::read_f64_matrix(bytes).map_err(|e| e.to_string())?;
    if m.cols < 2 {
        return Err(format!("{} columns", m.cols));
    }
    Ok((1..m.rows)
        .map(|r| {
            let (a, b) = (m.row(r - 1), m.row(r));
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            (dx * dx + dy * dy).sqrt()
        })
        .fold(0.0, |s, l| s + l))
}
