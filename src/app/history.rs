//! Undo and redo of design changes.
//!
//! Every change records the design it replaced. The changes of one gesture (a slider dragged
//! with the pointer held down) coalesce into one step, so an undo reverts the whole drag.

use crate::reward::Design;

/// At most this many designs are kept to undo.
const MAX_UNDO: usize = 100;

#[derive(Clone, Debug, Default)]
pub struct History {
    undo: Vec<Design>,
    redo: Vec<Design>,
    /// The last change was part of a gesture that may still go on.
    gesture_open: bool,
}

impl History {
    /// `before` is being replaced. `gesture`: this change continues the pointer gesture of
    /// the previous one (then `before` is not recorded again).
    pub fn record(&mut self, before: &Design, gesture: bool) {
        if !(gesture && self.gesture_open) {
            self.undo.push(before.clone());
            if self.undo.len() > MAX_UNDO {
                self.undo.remove(0);
            }
        }
        self.gesture_open = gesture;
        self.redo.clear();
    }

    /// The pointer is up: the next change starts a new step.
    pub fn end_gesture(&mut self) {
        self.gesture_open = false;
    }

    /// The design to go back to, given the current one (which becomes redoable).
    pub fn undo(&mut self, current: &Design) -> Option<Design> {
        let previous = self.undo.pop()?;
        self.redo.push(current.clone());
        self.gesture_open = false;
        Some(previous)
    }

    /// The design to go forward to, given the current one (which becomes undoable).
    pub fn redo(&mut self, current: &Design) -> Option<Design> {
        let next = self.redo.pop()?;
        self.undo.push(current.clone());
        self.gesture_open = false;
        Some(next)
    }

    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn named(name: &str) -> Design {
        Design {
            name: name.to_owned(),
            ..Design::default()
        }
    }

    #[test]
    fn a_drag_is_one_step_and_a_new_change_clears_redo() {
        let mut h = History::default();
        // a → b by a click, then b → c → d in one drag.
        h.record(&named("a"), false);
        h.record(&named("b"), true);
        h.record(&named("c"), true);
        assert_eq!(h.undo(&named("d")).unwrap().name, "b");
        assert_eq!(h.undo(&named("b")).unwrap().name, "a");
        assert!(h.undo(&named("a")).is_none());
        assert_eq!(h.redo(&named("a")).unwrap().name, "b");
        assert_eq!(h.redo(&named("b")).unwrap().name, "d");
        assert!(!h.can_redo());
        // Back one, then a new change: the redo list is gone.
        assert_eq!(h.undo(&named("d")).unwrap().name, "b");
        h.record(&named("b"), false);
        assert!(!h.can_redo());
        assert_eq!(h.undo(&named("e")).unwrap().name, "b");
    }

    #[test]
    fn two_drags_in_a_row_are_two_steps() {
        let mut h = History::default();
        h.record(&named("a"), true);
        h.record(&named("b"), true);
        // The pointer is released between the drags.
        h.end_gesture();
        h.record(&named("c"), true);
        h.record(&named("d"), true);
        assert_eq!(h.undo(&named("e")).unwrap().name, "c");
        assert_eq!(h.undo(&named("c")).unwrap().name, "a");
        assert!(!h.can_undo());
    }
}
