//! Embeds every route file in `tracks/` into the binary and the wasm module, so the app offers
//! all official tracks offline. Writes `$OUT_DIR/track_files.rs`: a sorted list of
//! `(file stem, bytes)` pairs.

use std::{env, fs, path::Path};

fn main() {
    let dir = Path::new(&env::var("CARGO_MANIFEST_DIR").unwrap()).join("tracks");
    println!("cargo::rerun-if-changed={}", dir.display());
    let mut stems: Vec<String> = fs::read_dir(&dir)
        .expect("tracks/ folder next to Cargo.toml")
        .filter_map(|entry| {
            let path = entry.ok()?.path();
            (path.extension()? == "npy").then(|| path.file_stem()?.to_str().map(str::to_owned))?
        })
        .collect();
    stems.sort();
    let mut out = String::from("pub(crate) static TRACK_FILES: &[(&str, &[u8])] = &[\n");
    for stem in &stems {
        let path = dir.join(format!("{stem}.npy"));
        out.push_str(&format!(
            "    ({stem:?}, include_bytes!({:?})),\n",
            path.display().to_string()
        ));
    }
    out.push_str("];\n");
    fs::write(
        Path::new(&env::var("OUT_DIR").unwrap()).join("track_files.rs"),
        out,
    )
    .unwrap();
}
