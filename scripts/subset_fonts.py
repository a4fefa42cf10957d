#!/usr/bin/env python3
"""Write the web app's fonts, fonts/*-subset.ttf, as subsets of egui's default fonts.

egui 0.37 bundles Ubuntu-Light (text) and Hack (code) whole: 0.67 MB raw, 0.29 MB brotli of a
page that should weigh 1.5 MB. The web app ships only Latin (with Latin-1 and Extended-A),
Greek and the punctuation, arrows, mathematical and technical signs its UI and formulas use,
without the TrueType hinting programs (egui's rasteriser, skrifa, hints unhinted outlines
itself); any other character (Cyrillic, CJK, emoji in a file name) is drawn by the browser,
which eframe asks for every glyph the fonts lack. `src/app/fonts.rs` installs them.

Run it again only to change the ranges (needs `pip install fonttools`):

    python3 scripts/subset_fonts.py ~/.cargo/registry/src/*/epaint_default_fonts-0.37.0/fonts

The output is deterministic for a fontTools version (4.69.1 wrote the committed files).
"""

import pathlib
import sys

from fontTools import subset

# Inclusive code point ranges kept of both fonts (a font keeps those it has).
RANGES = [
    (0x0020, 0x007E),  # Basic Latin
    (0x00A0, 0x017F),  # Latin-1 Supplement, Latin Extended-A
    (0x0300, 0x036F),  # combining diacritics (x̂, x̄ in the formulas)
    (0x0370, 0x03FF),  # Greek and Coptic (α, β, γ, ε, κ, θ, Δ, Σ)
    (0x1D00, 0x1DBF),  # phonetic extensions (modifier letters ᵀ, ᵏ, ᵢ)
    (0x2000, 0x206F),  # general punctuation (– — ‘ ’ “ ” … •)
    (0x2070, 0x209F),  # superscripts and subscripts
    (0x20A0, 0x20CF),  # currency signs
    (0x2100, 0x214F),  # letterlike symbols
    (0x2190, 0x21FF),  # arrows
    (0x2200, 0x22FF),  # mathematical operators (− √ ∞ ≈ ≠ ≤ ≥)
    (0x2300, 0x23FF),  # miscellaneous technical
    (0x2500, 0x257F),  # box drawing
    (0x25A0, 0x25FF),  # geometric shapes
    (0xFB00, 0xFB06),  # Latin ligatures (fi, fl)
    (0xFFFD, 0xFFFD),  # the replacement character
]

# (source file, output file, whether the licence asks for a new name). The Ubuntu Font
# Licence 1.0 §2(c): a modified version keeps the original's name with "derivative X"
# appended. Hack's (MIT and the Bitstream Vera licence) asks only that a modified font's
# name not contain "Bitstream" or "Vera".
FONTS = [
    ("Ubuntu-Light.ttf", "Ubuntu-Light-subset.ttf", True),
    ("Hack-Regular.ttf", "Hack-Regular-subset.ttf", False),
]
DERIVATIVE = " derivative Reward Studio"


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    source = pathlib.Path(sys.argv[1])
    out = pathlib.Path(__file__).resolve().parent.parent / "fonts"
    out.mkdir(exist_ok=True)
    unicodes = [u for low, high in RANGES for u in range(low, high + 1)]
    for name, output, rename in FONTS:
        options = subset.Options()
        options.hinting = False
        options.desubroutinize = True
        options.name_IDs = ["*"]  # keep the names, the copyright and the licence notice
        options.notdef_outline = True
        font = subset.load_font(str(source / name), options)
        subsetter = subset.Subsetter(options)
        subsetter.populate(unicodes=unicodes)
        subsetter.subset(font)
        if rename:
            for record in font["name"].names:
                if record.nameID in (1, 3, 4, 16):
                    record.string = record.toUnicode() + DERIVATIVE
                elif record.nameID == 6:  # PostScript names take no spaces
                    record.string = record.toUnicode() + DERIVATIVE.replace(" ", "-")
        # A fixed modification time: the same input writes the same bytes.
        font["head"].modified = font["head"].created
        subset.save_font(font, str(out / output), options)
        before = (source / name).stat().st_size
        after = (out / output).stat().st_size
        print(f"{output}: {before} -> {after} bytes, {len(font.getBestCmap())} characters")
    return 0


if __name__ == "__main__":
    sys.exit(main())
