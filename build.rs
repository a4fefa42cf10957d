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

/// The track the web build embeds: the catalog's `DEFAULT_TRACK`, what a first visit shows.
const EMBEDDED_ON_THE_WEB: &str = "reinvent_base";

fn main() {
    let dir = Path::new(&env::var("CARGO_MANIFEST_DIR").unwrap()).join("tracks");
    println!("cargo::rerun-if-changed={}", dir.display());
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

/// The centre line's length of a route file (columns 0 and 1 of a little-endian `f8` matrix in
/// C order), summed as `Entry::centre_length_m` documents: `sqrt(dx² + dy²)` per segment, in
/// order, from 0. The catalog's tests check it against the loaded track's, bit for bit.
fn centre_length_m(bytes: &[u8]) -> Result<f64, String> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" || bytes[6] != 1 {
        return Err("not a version-1 .npy file".to_owned());
    }
    let header_len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let header = std::str::from_utf8(bytes.get(10..10 + header_len).ok_or("short header")?)
        .map_err(|_| "header is not text")?;
    if !header.contains("'descr': '<f8'") || !header.contains("'fortran_order': False") {
        return Err(format!("not a C-order <f8 matrix: {header}"));
    }
    let shape = header
        .split("'shape': (")
        .nth(1)
        .and_then(|rest| rest.split(')').next())
        .ok_or("no shape")?;
    let dims: Vec<usize> = shape
        .split(',')
        .map(str::trim)
        .filter(|d| !d.is_empty())
        .map(|d| d.parse().map_err(|_| format!("shape {shape}")))
        .collect::<Result<_, _>>()?;
    let [rows, columns] = dims[..] else {
        return Err(format!("shape {shape} is not two-dimensional"));
    };
    let data = &bytes[10 + header_len..];
    if columns < 2 || data.len() != rows * columns * 8 {
        return Err(format!("{} data bytes for shape {shape}", data.len()));
    }
    let at = |row: usize, column: usize| {
        let i = (row * columns + column) * 8;
        f64::from_le_bytes(data[i..i + 8].try_into().unwrap())
    };
    Ok((1..rows)
        .map(|r| {
            let (dx, dy) = (at(r, 0) - at(r - 1, 0), at(r, 1) - at(r - 1, 1));
            (dx * dx + dy * dy).sqrt()
        })
        .fold(0.0, |s, l| s + l))
}
