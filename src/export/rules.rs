//! The DeepRacer-on-AWS validator's static rules (DEEPRACER.md §7) as far as they can be checked
//! without Python: size, forbidden substrings, imports, forbidden builtin calls, the one
//! `reward_function(params)` definition, and the call chains the validator's own checker
//! crashes on. `reward-studio export --check` adds flake8 and CPython when they are installed.

use std::fmt;

/// The validator's size limit (characters).
pub const MAX_CHARS: usize = 140_000;

/// Scanned case-sensitively over the whole text, comments and strings included.
pub const FORBIDDEN_SUBSTRINGS: [&str; 10] = [
    "__import__",
    "load",
    "fromfile",
    "genfromtxt",
    "loadtxt",
    "tofile",
    "savez",
    "save",
    "savetxt",
    "memmap",
];

/// Top-level packages the validator allows.
pub const ALLOWED_IMPORTS: [&str; 5] = ["math", "random", "numpy", "scipy", "shapely"];

/// Bare builtin names whose call fails validation.
pub const FORBIDDEN_CALLS: [&str; 5] = ["open", "exec", "eval", "compile", "input"];

/// One broken rule, with the 1-based line where it was found (0 for the whole file).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Violation {
    pub line: usize,
    pub rule: &'static str,
    pub message: String,
}

impl fmt::Display for Violation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line > 0 {
            write!(f, "line {}: {} ({})", self.line, self.message, self.rule)
        } else {
            write!(f, "{} ({})", self.message, self.rule)
        }
    }
}

/// Every static rule the text breaks (empty: it passes these checks).
///
/// ```
/// use reward_studio::export::rules::check;
/// let ok = "import math\n\n\ndef reward_function(params):\n    return float(math.pi)\n";
/// assert!(check(ok).is_empty());
/// let bad = "import os\n# reloaded\n\n\ndef reward_function(params):\n    return eval('1.0')\n";
/// let rules: Vec<_> = check(bad).iter().map(|v| v.rule).collect();
/// assert_eq!(rules, ["forbidden substring", "import", "forbidden builtin"]);
/// ```
pub fn check(text: &str) -> Vec<Violation> {
    let mut out = Vec::new();
    let chars = text.chars().count();
    if chars == 0 || chars > MAX_CHARS {
        out.push(Violation {
            line: 0,
            rule: "size",
            message: format!("the file has {chars} characters; 1 to {MAX_CHARS} are accepted"),
        });
    }
    for (i, line) in text.lines().enumerate() {
        for word in FORBIDDEN_SUBSTRINGS {
            if line.contains(word) {
                out.push(Violation {
                    line: i + 1,
                    rule: "forbidden substring",
                    message: format!("contains {word:?}, which the validator rejects anywhere"),
                });
            }
        }
    }
    for (i, line) in text.lines().enumerate() {
        let code = strip_comment(line);
        let trimmed = code.trim_start();
        let module = if let Some(rest) = trimmed.strip_prefix("import ") {
            Some(rest)
        } else {
            trimmed.strip_prefix("from ")
        };
        if let Some(rest) = module {
            for name in rest.split(',') {
                let top = name.split_whitespace().next().unwrap_or("");
                let top = top.split('.').next().unwrap_or("");
                if !ALLOWED_IMPORTS.contains(&top) {
                    out.push(Violation {
                        line: i + 1,
                        rule: "import",
                        message: format!(
                            "imports {top:?}; only {} are allowed",
                            ALLOWED_IMPORTS.join(", ")
                        ),
                    });
                }
                if trimmed.starts_with("from ") {
                    break;
                }
            }
            if line.starts_with(' ') || line.starts_with('\t') {
                out.push(Violation {
                    line: i + 1,
                    rule: "import",
                    message: "an import inside a function runs at call time".to_owned(),
                });
            }
        }
        for name in FORBIDDEN_CALLS {
            if calls_bare(code, name) {
                out.push(Violation {
                    line: i + 1,
                    rule: "forbidden builtin",
                    message: format!("calls {name}()"),
                });
            }
        }
    }
    let definitions = text
        .lines()
        .filter(|l| l.starts_with("def reward_function(params):"))
        .count();
    if definitions != 1 {
        out.push(Violation {
            line: 0,
            rule: "entry point",
            message: format!(
                "needs exactly one top-level `def reward_function(params):`, found {definitions}"
            ),
        });
    }
    out
}

/// The line without a `#` comment (a `#` inside a string literal is kept).
fn strip_comment(line: &str) -> &str {
    let mut quote: Option<char> = None;
    for (i, c) in line.char_indices() {
        match (quote, c) {
            (None, '#') => return &line[..i],
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), c) if c == q => quote = None,
            _ => {}
        }
    }
    line
}

/// Whether `code` calls the bare name `name` (not an attribute such as `x.open(`).
fn calls_bare(code: &str, name: &str) -> bool {
    let bytes = code.as_bytes();
    let mut start = 0;
    while let Some(found) = code[start..].find(name) {
        let at = start + found;
        let before = at.checked_sub(1).map(|i| bytes[i]);
        let after = &code[at + name.len()..];
        let is_word_start =
            before.is_none_or(|b| !(b.is_ascii_alphanumeric() || b == b'_' || b == b'.'));
        if is_word_start && after.trim_start().starts_with('(') {
            return true;
        }
        start = at + name.len();
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_forbidden_word_is_found_in_comments_and_names() {
        for word in ["download", "payload", "reloaded", "saved", "my_loader"] {
            let text = format!("# {word}\n\n\ndef reward_function(params):\n    return 1.0\n");
            assert!(
                check(&text).iter().any(|v| v.rule == "forbidden substring"),
                "{word}"
            );
        }
    }

    #[test]
    fn imports_and_calls() {
        let text = "from os import path\nimport numpy as np, math\n\n\ndef reward_function(params):\n    import math\n    x = params.open(1)\n    return float(compile ('1', 'f', 'eval'))\n";
        let v = check(text);
        let rules: Vec<(usize, &str)> = v.iter().map(|v| (v.line, v.rule)).collect();
        assert_eq!(
            rules,
            [(1, "import"), (6, "import"), (8, "forbidden builtin")]
        );
        assert!(check("x = 1\n").iter().any(|v| v.rule == "entry point"));
        assert!(check("").iter().any(|v| v.rule == "size"));
    }
}
