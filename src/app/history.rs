//! Undo and redo: of design changes, and of the track editor's drawing.
//!
//! Every change records the design it replaced. The changes of one gesture (a slider dragged
//! with the pointer held down) coalesce into one step, so an undo reverts the whole drag.

/// At most this many states are kept to undo.
const MAX_UNDO: usize = 100;

#[derive(Clone, Debug)]
pub struct History<T> {
    undo: Vec<T>,
    redo: Vec<T>,
    /// The last change was part of a gesture that may still go on.
    gesture_open: bool,
}

impl<T> Default for History<T> {
    fn default() -> Self {
        Self {
            undo: Vec::new(),
            redo: Vec::new(),
            gesture_open: false,
        }
    }
}

impl<T: Clone> History<T> {
    /// `before` is being replaced. `gesture`: this change continues the pointer gesture of
    /// the previous one (then `before` is not recorded again).
    pub fn record(&mut self, before: &T, gesture: bool) {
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
    pub fn undo(&mut self, current: &T) -> Option<T> {
        let previous = self.undo.pop()?;
        self.redo.push(current.clone());
        self.gesture_open = false;
        Some(previous)
    }

    /// The design to go forward to, given the current one (which becomes undoable).
    pub fn redo(&mut self, current: &T) -> Option<T> {
        let next = self.redo.pop()?;
        self.undo.push(current.clone());
        self.gesture_open = false;
        Some(next)
    }

    /// [`Self::redo`] when `forward`, else [`Self::undo`].
    pub fn step(&mut self, forward: bool, current: &T) -> Option<T> {
        if forward {
            self.redo(current)
        } else {
            self.undo(current)
        }
    }

    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }

    /// What the Undo and Redo buttons show.
    pub fn undo_state(&self) -> UndoState {
        UndoState {
            can_undo: self.can_undo(),
            can_redo: self.can_redo(),
        }
    }
}

/// Whether there is a change to undo and one to redo.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct UndoState {
    pub can_undo: bool,
    pub can_redo: bool,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reward::Design;

    fn named(name: &str) -> Design {
        Design {
            name: name.to_owned(),
            ..Design::default()
        }
    }

    #[test]
    fn a_drag_is_one_step_and_a_new_change_clears_redo() {
        let mut h = History::<Design>::default();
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
        let mut h = History::<Design>::default();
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
