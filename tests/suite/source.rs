//! Rules the source itself keeps. The layering of `src/` stays true: every `crate::…` (and `super::…` that leaves its layer)
//! path in library code names a layer below its own, as the layer map in the crate doc of
//! `src/lib.rs` orders them. Doc comments, comments, string literals and `#[cfg(test)]` items
//! are not dependencies and are skipped.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

/// The layers from the table in `src/lib.rs`'s crate doc, bottom first: each row's first cell
/// names one or more modules in backticks; modules on one row are beside each other.
fn layer_map(lib_rs: &str) -> BTreeMap<String, usize> {
    let mut map = BTreeMap::new();
    let rows = lib_rs
        .lines()
        .take_while(|l| l.starts_with("//!"))
        .map(|l| l.trim_start_matches("//!").trim())
        .filter(|l| l.starts_with('|') && !l.starts_with("|---") && !l.starts_with("| layer"));
    for (rank, row) in rows.enumerate() {
        let first_cell = row.trim_start_matches('|').split('|').next().unwrap_or("");
        for (k, name) in first_cell.split('`').enumerate() {
            if k % 2 == 1 {
                map.insert(name.to_owned(), rank);
            }
        }
    }
    map
}

/// What the lexer hands on: `text` with comments, string and char literals blanked and
/// `#[cfg(test)]` items removed (newlines kept, so that line numbers still hold), and the
/// string literals of the code that is left, each with its line and its value (escapes and
/// line continuations applied).
struct Lexed {
    code: String,
    strings: Vec<(usize, String)>,
}

fn lex(text: &str) -> Lexed {
    let chars: Vec<char> = text.chars().collect();
    let mut code = String::with_capacity(text.len());
    let mut strings = Vec::new();
    let mut i = 0;
    let blank = |c: char| if c == '\n' { '\n' } else { ' ' };
    let line_of = |code: &str| code.matches('\n').count() + 1;
    while i < chars.len() {
        let rest = &chars[i..];
        let starts = |s: &str| rest.iter().take(s.len()).copied().eq(s.chars());
        if starts("//") {
            while i < chars.len() && chars[i] != '\n' {
                i += 1;
            }
        } else if starts("/*") {
            let mut depth = 0;
            while i < chars.len() {
                if chars[i..].starts_with(&['/', '*']) {
                    depth += 1;
                    i += 2;
                } else if chars[i..].starts_with(&['*', '/']) {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    code.push(blank(chars[i]));
                    i += 1;
                }
            }
        } else if starts("r#\"") || starts("r\"") {
            let line = line_of(&code);
            let hashes = rest[1..].iter().take_while(|&&c| c == '#').count();
            let close: Vec<char> = std::iter::once('"')
                .chain(std::iter::repeat_n('#', hashes))
                .collect();
            i += 2 + hashes;
            let mut value = String::new();
            while i < chars.len() && !chars[i..].starts_with(&close) {
                value.push(chars[i]);
                code.push(blank(chars[i]));
                i += 1;
            }
            i += close.len();
            strings.push((line, value));
        } else if chars[i] == '"' {
            let line = line_of(&code);
            let mut value = String::new();
            i += 1;
            while i < chars.len() && chars[i] != '"' {
                if chars[i] == '\\' && i + 1 < chars.len() {
                    code.push(' ');
                    i += 1;
                    match chars[i] {
                        'n' => value.push('\n'),
                        't' => value.push('\t'),
                        '\n' => {
                            // A line continuation: the newline and the next line's indent go.
                            while i + 1 < chars.len() && chars[i + 1].is_whitespace() {
                                code.push(blank(chars[i]));
                                i += 1;
                            }
                        }
                        c => value.push(c),
                    }
                } else {
                    value.push(chars[i]);
                }
                code.push(blank(chars[i]));
                i += 1;
            }
            i += 1;
            strings.push((line, value));
        } else if chars[i] == '\'' && (starts("'\\") || rest.get(2) == Some(&'\'')) {
            // A char literal ('{', '\n', '\''); a lifetime ('a) has no closing quote there.
            i += 1;
            while i < chars.len() && chars[i] != '\'' {
                if chars[i] == '\\' {
                    i += 1;
                }
                i += 1;
            }
            i += 1;
        } else if starts("#[cfg(test)]") {
            i += "#[cfg(test)]".len();
            skip_item(&chars, &mut i, &mut code);
        } else {
            code.push(chars[i]);
            i += 1;
        }
    }
    Lexed { code, strings }
}

/// Skips the item that starts at `i`: up to a `;` before any brace, or to the brace that
/// closes its first `{`. Only newlines are kept.
fn skip_item(chars: &[char], i: &mut usize, out: &mut String) {
    let mut depth = 0usize;
    while *i < chars.len() {
        let c = chars[*i];
        *i += 1;
        if c == '\n' {
            out.push('\n');
        }
        match c {
            ';' if depth == 0 => return,
            '{' => depth += 1,
            '}' => {
                depth -= 1;
                if depth == 0 {
                    return;
                }
            }
            _ => {}
        }
    }
}

/// The module path of a source file: `src/sim/car.rs` → `[sim, car]`, `src/sim/mod.rs` →
/// `[sim]`.
fn module_path(src: &Path, file: &Path) -> Vec<String> {
    let mut parts: Vec<String> = file
        .strip_prefix(src)
        .unwrap()
        .with_extension("")
        .iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    if parts.last().map(String::as_str) == Some("mod") {
        parts.pop();
    }
    parts
}

fn is_ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// The top-level modules that `code` (of the file at `module`) names, with their line numbers:
/// `crate::x…`, `crate::{x, y…}` and `super::…` paths that reach the crate root.
fn references(code: &str, module: &[String]) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    for (n, line) in code.lines().enumerate() {
        let mut rest = line;
        while let Some(at) = rest.find("crate::").or_else(|| rest.find("super::")) {
            let before_ok = !rest[..at].ends_with(is_ident);
            let (depth, mut tail) = if rest[at..].starts_with("crate::") {
                (None, &rest[at + "crate::".len()..])
            } else {
                let mut tail = &rest[at..];
                let mut count = 0;
                while let Some(t) = tail.strip_prefix("super::") {
                    count += 1;
                    tail = t;
                }
                (Some(count), tail)
            };
            let reaches_root = match depth {
                None => true,
                Some(count) => count >= module.len(),
            };
            if before_ok && reaches_root {
                if let Some(group) = tail.strip_prefix('{') {
                    let end = group.find('}').unwrap_or(group.len());
                    for name in group[..end].split(',') {
                        let name: String =
                            name.trim().chars().take_while(|&c| is_ident(c)).collect();
                        if !name.is_empty() {
                            out.push((n + 1, name));
                        }
                    }
                } else {
                    let name: String = tail.chars().take_while(|&c| is_ident(c)).collect();
                    out.push((n + 1, name));
                }
            }
            tail = &tail[tail.len().min(1)..];
            rest = tail;
        }
    }
    out
}

/// Every `.rs` file below `src`, sorted, as (its path from the repository, its text).
fn sources(src: &Path) -> Vec<(String, String)> {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    files.sort();
    files
        .into_iter()
        .map(|file| {
            let shown = file.strip_prefix(src.parent().unwrap()).unwrap();
            (
                shown.display().to_string(),
                fs::read_to_string(&file).unwrap(),
            )
        })
        .collect()
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// Every edge of `src/` that runs up or across the map, as "file:line: a → b (why)".
fn violations(src: &Path) -> Vec<String> {
    let map = layer_map(&fs::read_to_string(src.join("lib.rs")).unwrap());
    let mut files = Vec::new();
    rust_files(src, &mut files);
    files.sort();
    let mut out = Vec::new();
    for file in files {
        let module = module_path(src, &file);
        let Some(own) = module.first().filter(|m| *m != "lib" && *m != "main") else {
            continue;
        };
        let shown = file.strip_prefix(src.parent().unwrap()).unwrap().display();
        let Some(&own_rank) = map.get(own) else {
            out.push(format!(
                "{shown}: module `{own}` is not on the layer map in src/lib.rs"
            ));
            continue;
        };
        let code = lex(&fs::read_to_string(&file).unwrap()).code;
        for (line, target) in references(&code, &module) {
            if &target == own {
                continue;
            }
            match map.get(&target) {
                Some(&rank) if rank < own_rank => {}
                Some(&rank) => out.push(format!(
                    "{shown}:{line}: {own} → {target} runs {} the layer map",
                    if rank == own_rank { "across" } else { "up" }
                )),
                None => out.push(format!(
                    "{shown}:{line}: {own} → `{target}`, not a layer of src/lib.rs"
                )),
            }
        }
    }
    out
}

#[test]
fn every_import_runs_down_the_layer_map() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let map = layer_map(&fs::read_to_string(src.join("lib.rs")).unwrap());
    for layer in [
        "util",
        "geom",
        "track",
        "deepracer",
        "reward",
        "sim",
        "app",
        "web",
    ] {
        assert!(map.contains_key(layer), "{layer} missing from {map:?}");
    }
    assert!(map["util"] < map["geom"] && map["sim"] < map["policy"]);
    assert!(map["policy"] < map["drivers"] && map["analysis"] == map["export"]);
    let found = violations(&src);
    assert!(
        found.is_empty(),
        "edges against the layer map:\n{}",
        found.join("\n")
    );
}

#[test]
fn the_checker_sees_paths_and_skips_what_is_not_code() {
    let module = ["track".to_owned(), "drawn".to_owned()];
    let code = lex("use crate::sim::car::CarModel;\n\
         use crate::{geom::segment, util::math};\n\
         // use crate::app::Hidden;\n\
         /// [`crate::export`]\n\
         let s = \"crate::cli\"; let c = '{';\n\
         fn f<'a>(x: &'a str) { super::super::drivers::Greedy::default(); }\n\
         #[cfg(test)]\n\
         mod tests { use crate::train::Trainer; fn g() { let _ = '}'; } }\n\
         use super::Track;\n")
    .code;
    let names: Vec<(usize, String)> = references(&code, &module);
    assert_eq!(
        names,
        [
            (1, "sim".to_owned()),
            (2, "geom".to_owned()),
            (2, "util".to_owned()),
            (6, "drivers".to_owned())
        ]
    );
}

#[test]
fn an_upward_import_fails_the_check() {
    // A copy of src/ with one upward edge added: the geometry layer importing the simulator.
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let copy = std::env::temp_dir().join(format!("layers-check-{}", std::process::id()));
    let _ = fs::remove_dir_all(&copy);
    let copy_src = copy.join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    for file in &files {
        let target = copy_src.join(file.strip_prefix(&src).unwrap());
        fs::create_dir_all(target.parent().unwrap()).unwrap();
        fs::copy(file, &target).unwrap();
    }
    let spline = copy_src.join("geom/spline.rs");
    let text = fs::read_to_string(&spline).unwrap();
    fs::write(&spline, format!("use crate::sim::Simulator;\n{text}")).unwrap();
    let found = violations(&copy_src);
    fs::remove_dir_all(&copy).unwrap();
    assert_eq!(
        found,
        ["src/geom/spline.rs:1: geom → sim runs up the layer map"]
    );
}

/// Every string literal of library code in `src/` with a run of three or more spaces after a
/// word: the mark of a line continuation lost when a long text was re-wrapped (a tooltip that
/// reads "in                  use"). Indentation after a newline is fine.
fn spaced_strings(src: &Path) -> Vec<String> {
    let mut out = Vec::new();
    for (shown, text) in sources(src) {
        for (line, value) in lex(&text).strings {
            let gap = value.split('\n').any(|l| l.trim_start().contains("   "));
            if gap {
                out.push(format!("{shown}:{line}: {value:?}"));
            }
        }
    }
    out
}

#[test]
fn no_text_carries_the_spaces_of_a_lost_line_continuation() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let found = spaced_strings(&src);
    assert!(
        found.is_empty(),
        "runs of spaces inside texts:\n{}",
        found.join("\n")
    );
}

#[test]
fn continuations_and_escapes_are_read_as_rustc_reads_them() {
    let lexed =
        lex("let a = \"one \\\n        two\";\nlet b = \"x\\n    y\";\nlet c = \"in      use\";\n");
    let values: Vec<&str> = lexed.strings.iter().map(|(_, v)| v.as_str()).collect();
    assert_eq!(values, ["one two", "x\n    y", "in      use"]);
    assert_eq!(lexed.strings[2].0, 4); // the continuation is a line of the source
}

/// Doc blocks whose one-line summary is followed at once by another sentence: the mark of a
/// doc line left behind when the item under it moved (the next item's own doc then reads as
/// two summaries, and the item the stray line described has none). A summary that goes on is
/// its own paragraph: a blank `///` line follows it.
fn merged_doc_summaries(src: &Path) -> Vec<String> {
    let mut out = Vec::new();
    for (shown, text) in sources(src) {
        let lines: Vec<&str> = text.lines().map(str::trim).collect();
        for (n, pair) in lines.windows(2).enumerate() {
            let starts_block = n == 0 || !lines[n - 1].starts_with("///");
            let (Some(first), Some(second)) =
                (pair[0].strip_prefix("/// "), pair[1].strip_prefix("/// "))
            else {
                continue;
            };
            if starts_block
                && first.ends_with('.')
                && second.starts_with(|c: char| c.is_uppercase())
            {
                out.push(format!("{shown}:{}: {first:?} then {second:?}", n + 1));
            }
        }
    }
    out
}

#[test]
fn every_doc_summary_is_its_own_paragraph() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let found = merged_doc_summaries(&src);
    assert!(
        found.is_empty(),
        "doc blocks with two summaries:\n{}",
        found.join("\n")
    );
}

/// The entries of the source tree in `docs/design.md` (its first code block, under `src/`): each
/// folder's name and the text beside it.
fn design_tree(design_md: &str) -> Vec<(String, String)> {
    let block = design_md
        .split("```\nsrc/\n")
        .nth(1)
        .and_then(|rest| rest.split("```").next())
        .expect("docs/design.md has the tree of src/");
    let mut entries: Vec<(String, String)> = Vec::new();
    for line in block.lines() {
        match line.strip_prefix("  ") {
            Some(rest) if !rest.starts_with(' ') => {
                let (name, text) = rest.split_once(' ').unwrap_or((rest, ""));
                entries.push((name.to_owned(), text.to_owned()));
            }
            // A continuation of the entry above; the lines after the tree of src/ end it.
            Some(rest) => {
                if let Some((_, text)) = entries.last_mut() {
                    text.push(' ');
                    text.push_str(rest);
                }
            }
            None => break,
        }
    }
    entries
}

/// The design notes' tree names every folder of `src/` and, in each (but `app/`, which has its
/// own tree below it), every file and subfolder but `mod.rs`.
#[test]
fn the_design_notes_tree_is_the_source_tree() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let design = fs::read_to_string(root.join("docs/design.md")).unwrap();
    let entries = design_tree(&design);
    let mut missing = Vec::new();
    for entry in fs::read_dir(root.join("src")).unwrap() {
        let entry = entry.unwrap();
        let name = entry.file_name().to_string_lossy().into_owned();
        let key = if entry.path().is_dir() {
            format!("{name}/")
        } else {
            name.clone()
        };
        let Some((_, text)) = entries.iter().find(|(n, _)| *n == key) else {
            missing.push(format!("src/{key}"));
            continue;
        };
        if !entry.path().is_dir() || name == "app" {
            continue;
        }
        for child in fs::read_dir(entry.path()).unwrap() {
            let child = child.unwrap();
            let child_name = child.file_name().to_string_lossy().into_owned();
            let shown = if child.path().is_dir() {
                format!("{child_name}/")
            } else {
                child_name.clone()
            };
            if child_name != "mod.rs" && !text.contains(&shown) {
                missing.push(format!("src/{key}{shown}"));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "docs/design.md's tree lacks: {missing:?}"
    );
}

/// The repository's own text files (not `target/`, the vendored crate, the tracks or data).
fn repository_texts(root: &Path) -> Vec<(String, String)> {
    const TEXT: [&str; 10] = [
        "rs", "md", "toml", "sh", "mjs", "js", "py", "html", "txt", "run",
    ];
    let mut out = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            let relative = path
                .strip_prefix(root)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            if path.is_dir() {
                let skipped = [
                    "target",
                    "vendor",
                    "tracks",
                    "node_modules",
                    ".git",
                    "fonts",
                ];
                if !skipped.contains(&&name[..]) && relative != "tests/data" {
                    stack.push(path);
                }
            } else if TEXT.contains(&path.extension().map_or(&name[..], |e| e.to_str().unwrap()))
                && let Ok(text) = fs::read_to_string(&path)
            {
                out.push((relative, text));
            }
        }
    }
    out.sort();
    out
}

/// The word [`development_datings`] looks for, spelt so that this file does not hold it.
const SITTING: &str = concat!("ses", "sion");

/// Where `text` dates something by the history of its writing rather than by a version, a
/// commit or a date: the word [`SITTING`] numbered ("… 5", "…s 16–18", "…-5") or relative
/// ("this …", "the last …"). A user's saved one ("the saved …") is the app's own word and
/// passes.
fn development_datings(text: &str) -> Vec<String> {
    let lower = text.to_lowercase();
    let mut found = Vec::new();
    for (at, _) in lower.match_indices(SITTING) {
        let before = lower[..at].trim_end_matches(' ');
        let after = lower[at + SITTING.len()..].trim_start_matches('s');
        let after = after.trim_start_matches([' ', '-']);
        let previous_word = before
            .rsplit(|c: char| !c.is_alphanumeric())
            .next()
            .unwrap_or("");
        let numbered = after.starts_with(|c: char| c.is_ascii_digit());
        let relative = [
            "this", "last", "next", "previous", "earlier", "later", "same", "that",
        ]
        .contains(&previous_word);
        if numbered || relative {
            let line = lower[..at].matches('\n').count() + 1;
            let end = (at + 30).min(lower.len());
            let end = (end..=lower.len())
                .find(|&i| lower.is_char_boundary(i))
                .unwrap();
            found.push(format!("line {line}: …{}…", &text[at..end]));
        }
    }
    found
}

#[test]
fn the_dating_check_finds_history_and_passes_the_users_session() {
    let w = SITTING;
    assert_eq!(
        development_datings(&format!("the saved {w}'s track")).len(),
        0
    );
    assert_eq!(
        development_datings(&format!("Could not restore the saved {w} (")).len(),
        0
    );
    for dated in [
        format!("before {w} 13"),
        format!("S{}-5 save", &w[1..]),
        format!("{w}s 16–18"),
        format!("measured this {w}"),
        format!("as the last {w} did"),
        format!("({w} 4)"),
    ] {
        assert_eq!(development_datings(&dated).len(), 1, "{dated}");
    }
}

/// Readers of the code and the docs have no development history: a version, a commit or a
/// date says when.
#[test]
fn no_text_dates_anything_by_development_history() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let texts = repository_texts(root);
    assert!(texts.iter().any(|(path, _)| path == "docs/measurements.md"));
    let found: Vec<String> = texts
        .iter()
        .flat_map(|(path, text)| {
            development_datings(text)
                .into_iter()
                .map(move |hit| format!("{path} {hit}"))
        })
        .collect();
    assert!(
        found.is_empty(),
        "dated by development history:\n{}",
        found.join("\n")
    );
}

/// The changelog's latest version is the crate's (the app and every export show it).
#[test]
fn the_changelog_names_the_crates_version() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let changelog = fs::read_to_string(root.join("CHANGELOG.md")).unwrap();
    let latest = changelog
        .lines()
        .filter_map(|line| line.strip_prefix("## ["))
        .map(|rest| rest.split(']').next().unwrap())
        .find(|version| *version != "Unreleased")
        .expect("CHANGELOG.md has a released version");
    assert_eq!(latest, env!("CARGO_PKG_VERSION"));
}

/// The relative link targets (`](path)`) and the backticked repository paths (`` `src/…` ``) of
/// a Markdown text.
fn named_paths(markdown: &str) -> Vec<String> {
    let mut out = Vec::new();
    for piece in markdown.split("](").skip(1) {
        let target = piece.split([')', '#', ' ']).next().unwrap_or("");
        if !target.is_empty() && !target.contains("://") && !target.starts_with("mailto:") {
            out.push(target.to_owned());
        }
    }
    for (i, piece) in markdown.split('`').enumerate() {
        let roots = [
            "src/", "tests/", "docs/", "scripts/", "web/", "benches/", "tracks/",
        ];
        let is_path = i % 2 == 1
            && roots.iter().any(|r| piece.starts_with(r))
            && !piece.contains([' ', '*', '{', '<', '…'])
            && piece
                .rsplit('/')
                .next()
                .is_some_and(|last| last.contains('.'));
        if is_path {
            out.push(piece.split(':').next().unwrap().to_owned());
        }
    }
    out
}

/// No doc names a file that is not there: the README's and the docs' links, and the source
/// paths they quote in backticks.
#[test]
fn every_file_the_docs_name_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut docs = vec![root.join("README.md"), root.join("CHANGELOG.md")];
    for entry in fs::read_dir(root.join("docs")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "md") {
            docs.push(path);
        }
    }
    let mut missing = Vec::new();
    for doc in &docs {
        let text = fs::read_to_string(doc).unwrap();
        let here = doc.parent().unwrap();
        for named in named_paths(&text) {
            // Links are relative to the file; backticked paths to the repository's root.
            if !here.join(&named).exists() && !root.join(&named).exists() {
                missing.push(format!(
                    "{}: {named}",
                    doc.strip_prefix(root).unwrap().display()
                ));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "named but missing:\n{}",
        missing.join("\n")
    );
}

#[test]
fn named_paths_reads_links_and_backticked_paths() {
    let text = "See [the tests](docs/testing.md#x) and `src/reward/engine.rs`, not `src/{a,b}.rs`, \
                [a site](https://example.com) or `reward-studio score`.";
    assert_eq!(
        named_paths(text),
        ["docs/testing.md", "src/reward/engine.rs"]
    );
}
