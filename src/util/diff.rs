//! A line diff: what changed between two texts, as the lines kept, removed and added (the
//! longest common subsequence of their lines), for showing a rewrite before it is applied.
//!
//! ```
//! use reward_studio::util::diff::{Change, diff_lines};
//! let changes = diff_lines("import math\nx = 1\n", "x = 1\n");
//! assert_eq!(changes, [Change::Removed(1, "import math".into()), Change::Kept(2, 1, "x = 1".into())]);
//! ```

/// One line of a diff, with its 1-based line numbers.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Change {
    /// In both: its line in the old text and in the new.
    Kept(usize, usize, String),
    /// Only in the old text.
    Removed(usize, String),
    /// Only in the new text.
    Added(usize, String),
}

impl Change {
    pub fn is_change(&self) -> bool {
        !matches!(self, Self::Kept(..))
    }

    /// The line as a unified diff shows it (`-`, `+` or a space first).
    pub fn unified(&self) -> String {
        match self {
            Self::Kept(_, _, line) => format!(" {line}"),
            Self::Removed(_, line) => format!("-{line}"),
            Self::Added(_, line) => format!("+{line}"),
        }
    }
}

/// The changes that turn `old` into `new`, in order. Quadratic in the line counts: meant for
/// files the size of a reward function (up to a few thousand lines).
pub fn diff_lines(old: &str, new: &str) -> Vec<Change> {
    let a: Vec<&str> = old.lines().collect();
    let b: Vec<&str> = new.lines().collect();
    // lcs[i][j]: the longest common subsequence of a[i..] and b[j..].
    let mut lcs = vec![vec![0u32; b.len() + 1]; a.len() + 1];
    for i in (0..a.len()).rev() {
        for j in (0..b.len()).rev() {
            lcs[i][j] = if a[i] == b[j] {
                lcs[i + 1][j + 1] + 1
            } else {
                lcs[i + 1][j].max(lcs[i][j + 1])
            };
        }
    }
    let (mut i, mut j) = (0, 0);
    let mut out = Vec::with_capacity(a.len().max(b.len()));
    while i < a.len() || j < b.len() {
        if i < a.len() && j < b.len() && a[i] == b[j] {
            out.push(Change::Kept(i + 1, j + 1, a[i].to_owned()));
            i += 1;
            j += 1;
        } else if i < a.len() && (j == b.len() || lcs[i + 1][j] >= lcs[i][j + 1]) {
            // Removals first, as a unified diff shows a changed line.
            out.push(Change::Removed(i + 1, a[i].to_owned()));
            i += 1;
        } else {
            out.push(Change::Added(j + 1, b[j].to_owned()));
            j += 1;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_changed_line_is_removed_then_added_and_the_rest_kept() {
        let changes = diff_lines("a\nb=1\nc\n", "a\nb = 1\nc\nd\n");
        assert_eq!(
            changes,
            [
                Change::Kept(1, 1, "a".into()),
                Change::Removed(2, "b=1".into()),
                Change::Added(2, "b = 1".into()),
                Change::Kept(3, 3, "c".into()),
                Change::Added(4, "d".into()),
            ]
        );
        assert_eq!(changes.iter().filter(|c| c.is_change()).count(), 3);
        assert!(
            diff_lines("same\n", "same\n")
                .iter()
                .all(|c| !c.is_change())
        );
        assert_eq!(diff_lines("", "x"), [Change::Added(1, "x".into())]);
    }
}
