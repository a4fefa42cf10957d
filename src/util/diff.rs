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

/// The most cells of the longest-common-subsequence table (lines of the old middle × lines of
/// the new): 16 MB of counts. Past it the middle is shown as removed, then added.
pub const MAX_TABLE_CELLS: usize = 4_000_000;

/// The changes that turn `old` into `new`, in order. The lines the texts begin and end with
/// are kept at once (a fix changes a few lines of a file); what differs between them is
/// diffed by its longest common subsequence, quadratic in its line counts up to
/// [`MAX_TABLE_CELLS`], and beyond that (a file from elsewhere may be huge) given as every old
/// line removed and every new one added: still the right changes, no longer the fewest.
pub fn diff_lines(old: &str, new: &str) -> Vec<Change> {
    let a: Vec<&str> = old.lines().collect();
    let b: Vec<&str> = new.lines().collect();
    let prefix = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let suffix = a[prefix..]
        .iter()
        .rev()
        .zip(b[prefix..].iter().rev())
        .take_while(|(x, y)| x == y)
        .count();
    let mut out = Vec::with_capacity(a.len().max(b.len()));
    for (k, line) in a[..prefix].iter().enumerate() {
        out.push(Change::Kept(k + 1, k + 1, (*line).to_owned()));
    }
    let (middle_a, middle_b) = (&a[prefix..a.len() - suffix], &b[prefix..b.len() - suffix]);
    diff_middle(middle_a, middle_b, prefix, &mut out);
    for k in 0..suffix {
        let (i, j) = (a.len() - suffix + k, b.len() - suffix + k);
        out.push(Change::Kept(i + 1, j + 1, a[i].to_owned()));
    }
    out
}

/// The changes between `a` and `b`, which start after `offset` equal lines.
fn diff_middle(a: &[&str], b: &[&str], offset: usize, out: &mut Vec<Change>) {
    let cells = (a.len() + 1).saturating_mul(b.len() + 1);
    if cells > MAX_TABLE_CELLS {
        out.extend((0..a.len()).map(|i| Change::Removed(offset + i + 1, a[i].to_owned())));
        out.extend((0..b.len()).map(|j| Change::Added(offset + j + 1, b[j].to_owned())));
        return;
    }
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
    while i < a.len() || j < b.len() {
        if i < a.len() && j < b.len() && a[i] == b[j] {
            out.push(Change::Kept(
                offset + i + 1,
                offset + j + 1,
                a[i].to_owned(),
            ));
            i += 1;
            j += 1;
        } else if i < a.len() && (j == b.len() || lcs[i + 1][j] >= lcs[i][j + 1]) {
            // Removals first, as a unified diff shows a changed line.
            out.push(Change::Removed(offset + i + 1, a[i].to_owned()));
            i += 1;
        } else {
            out.push(Change::Added(offset + j + 1, b[j].to_owned()));
            j += 1;
        }
    }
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

    /// The texts a diff's lines rebuild: (old, new).
    fn rebuilt(changes: &[Change]) -> (Vec<String>, Vec<String>) {
        let (mut old, mut new) = (Vec::new(), Vec::new());
        for change in changes {
            match change {
                Change::Kept(i, j, line) => {
                    assert_eq!((old.len() + 1, new.len() + 1), (*i, *j));
                    old.push(line.clone());
                    new.push(line.clone());
                }
                Change::Removed(i, line) => {
                    assert_eq!(old.len() + 1, *i);
                    old.push(line.clone());
                }
                Change::Added(j, line) => {
                    assert_eq!(new.len() + 1, *j);
                    new.push(line.clone());
                }
            }
        }
        (old, new)
    }

    /// A huge file with one line changed is diffed by its ends, not a table of its lines
    /// squared; two huge files that differ everywhere are removed and added, correctly.
    #[test]
    fn huge_files_diff_in_linear_memory_and_rebuild_both_texts() {
        let old: String = (0..20_000).map(|k| format!("x{k} = {k}\n")).collect();
        let new = old.replace("x10000 = 10000\n", "x10000 = 1\n");
        let changes = diff_lines(&old, &new);
        let changed: Vec<_> = changes.iter().filter(|c| c.is_change()).collect();
        assert_eq!(
            changed,
            [
                &Change::Removed(10_001, "x10000 = 10000".into()),
                &Change::Added(10_001, "x10000 = 1".into())
            ]
        );
        let other: String = (0..5_000).map(|k| format!("y{k}\n")).collect();
        let changes = diff_lines(&old, &other);
        let (a, b) = rebuilt(&changes);
        assert_eq!((a.join("\n") + "\n", b.join("\n") + "\n"), (old, other));
        let (a, b) = rebuilt(&diff_lines("a\nb\nc\nd\n", "a\nc\nd\ne\n"));
        assert_eq!((a.len(), b.len()), (4, 4));
    }
}
