//! The web app's fonts: egui's Ubuntu-Light (text) and Hack (code), cut down to Latin, Greek
//! and the signs the app shows (`fonts/README.md`; `scripts/subset_fonts.py` writes them).
//! egui's own copies are whole fonts with their hinting programs, 0.67 MB of the page against
//! 0.17 MB here; the browser draws any character these lack (eframe asks it for every missing
//! glyph). The desktop app keeps egui's whole fonts.
//!
//! ```
//! let fonts = reward_studio::app::fonts::definitions();
//! assert_eq!(fonts.families[&egui::FontFamily::Monospace][0], "Hack");
//! assert_eq!(fonts.families[&egui::FontFamily::Proportional][0], "Ubuntu-Light");
//! // Drawn unhinted: the cut-down copies have no hinting programs to run.
//! assert!(fonts.font_data.values().all(|font| font.tweak.hinting == Some(false)));
//! ```

use std::sync::Arc;

use egui::{FontData, FontDefinitions, FontFamily};

/// Ubuntu-Light, cut down: Latin, Greek and the signs the formulas use.
pub const UBUNTU_LIGHT: &[u8] = include_bytes!("../../fonts/Ubuntu-Light-subset.ttf");
/// Hack, cut down the same way, with the box-drawing characters, for code.
pub const HACK_REGULAR: &[u8] = include_bytes!("../../fonts/Hack-Regular-subset.ttf");

/// egui's default families on the cut-down fonts: text in Ubuntu-Light, code in Hack, each
/// falling back to the other for a character it lacks (egui's own default falls back from
/// Hack to Ubuntu-Light).
pub fn definitions() -> FontDefinitions {
    let mut fonts = FontDefinitions::empty();
    for (name, bytes) in [("Ubuntu-Light", UBUNTU_LIGHT), ("Hack", HACK_REGULAR)] {
        // Unhinted, as egui drew every font before 0.37: the cut-down copies carry no hinting
        // programs, so egui's hinting would run skrifa's autohinter in their place, whose
        // analysis of each font is part of the first frame (docs/measurements.md, "First frame").
        let mut data = FontData::from_static(bytes);
        data.tweak.hinting = Some(false);
        fonts.font_data.insert(name.to_owned(), Arc::new(data));
    }
    let family = |names: [&str; 2]| names.map(str::to_owned).to_vec();
    fonts
        .families
        .insert(FontFamily::Proportional, family(["Ubuntu-Light", "Hack"]));
    fonts
        .families
        .insert(FontFamily::Monospace, family(["Hack", "Ubuntu-Light"]));
    fonts
}

#[cfg(all(test, not(target_arch = "wasm32")))]
mod tests {
    use super::*;

    /// The characters of `text` that `fonts` draw in `family`.
    fn drawn(fonts: FontDefinitions, family: &FontFamily, text: &str) -> Vec<char> {
        let ctx = egui::Context::default();
        ctx.set_fonts(fonts);
        ctx.run_ui(egui::RawInput::default(), |_| {})
            .drop_without_applying_deltas();
        let font = egui::FontId::new(14.0, family.clone());
        ctx.fonts_mut(|f| text.chars().filter(|c| f.has_glyph(&font, *c)).collect())
    }

    /// The characters of the app's sources outside comments: what its labels, tooltips and
    /// formulas can show.
    fn source_characters() -> String {
        let mut chars: Vec<char> = Vec::new();
        let root = concat!(env!("CARGO_MANIFEST_DIR"), "/src");
        let mut dirs = vec![std::path::PathBuf::from(root)];
        while let Some(dir) = dirs.pop() {
            for entry in std::fs::read_dir(&dir).unwrap() {
                let path = entry.unwrap().path();
                if path.is_dir() {
                    dirs.push(path);
                } else if path.extension().is_some_and(|e| e == "rs") {
                    let text = std::fs::read_to_string(&path).unwrap();
                    let code = text.lines().filter(|l| !l.trim_start().starts_with("//"));
                    chars.extend(code.flat_map(str::chars).filter(|c| !c.is_ascii()));
                }
            }
        }
        chars.sort_unstable();
        chars.dedup();
        chars.into_iter().collect()
    }

    /// Every character of the sources that egui's whole fonts draw, the cut-down ones draw
    /// too, in both families (and printable ASCII, of course).
    #[test]
    fn the_subsets_draw_every_character_the_whole_fonts_draw_in_the_sources() {
        let text = source_characters() + &(' '..='~').collect::<String>();
        assert!(text.contains('κ') && text.contains('≤'), "{text}");
        for family in [FontFamily::Proportional, FontFamily::Monospace] {
            let whole = drawn(FontDefinitions::default(), &family, &text);
            let subset = drawn(definitions(), &family, &text);
            let lost: String = whole.iter().filter(|c| !subset.contains(c)).collect();
            assert!(lost.is_empty(), "{family:?} lost {lost:?}");
            assert!(whole.len() > 95, "{}", whole.len());
        }
    }
}
