//! Undo and redo: before each edit (a pour or dig held down, a rock ball, a source or a body
//! placed, sources cleared, a reset, a world loaded) the whole world is kept as a world file's
//! bytes (`loam_core::WorldFile`, compressed: a sand world is mostly empty or full voxels at
//! rest), so that undo gives back that world exactly, mass to the unit and time with it.
//!
//! Memory is bounded: at most [`UNDO_DEPTH`] worlds are kept, undo and redo together (a new edit
//! drops what could be redone), the oldest dropped first.

use std::collections::VecDeque;

/// Most worlds kept for undo and redo together.
pub const UNDO_DEPTH: usize = 32;

/// A world kept for undo or redo, and the edit it came before.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Snapshot {
    /// What the edit was ("pour", "rock", ...).
    pub what: &'static str,
    /// The world file's bytes.
    pub bytes: Vec<u8>,
}

/// The worlds to go back and forward to.
#[derive(Debug, Default)]
pub struct History {
    undo: VecDeque<Snapshot>,
    redo: Vec<Snapshot>,
}

impl History {
    /// Keeps the world before an edit; what could be redone is dropped, and the oldest world
    /// when more than [`UNDO_DEPTH`] are kept.
    pub fn push(&mut self, before: Snapshot) {
        self.redo.clear();
        self.undo.push_back(before);
        while self.undo.len() > UNDO_DEPTH {
            self.undo.pop_front();
        }
    }

    /// The world before the last edit, keeping `now` to redo; `None` (and `now` dropped) when
    /// there is nothing to undo.
    pub fn undo(&mut self, now: Snapshot) -> Option<Snapshot> {
        let back = self.undo.pop_back()?;
        self.redo.push(Snapshot { what: back.what, ..now });
        Some(back)
    }

    /// The world the last undo left, keeping `now` to undo again; `None` when nothing was undone.
    pub fn redo(&mut self, now: Snapshot) -> Option<Snapshot> {
        let forward = self.redo.pop()?;
        self.undo.push_back(Snapshot { what: forward.what, ..now });
        Some(forward)
    }

    /// Edits that can be undone.
    pub fn undo_len(&self) -> usize {
        self.undo.len()
    }

    /// Undos that can be redone.
    pub fn redo_len(&self) -> usize {
        self.redo.len()
    }

    /// The edit the next undo takes back.
    pub fn next_undo(&self) -> Option<&'static str> {
        self.undo.back().map(|s| s.what)
    }

    /// Bytes held, undo and redo together.
    pub fn bytes(&self) -> usize {
        self.undo.iter().chain(&self.redo).map(|s| s.bytes.len()).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn snap(what: &'static str, b: u8) -> Snapshot {
        Snapshot { what, bytes: vec![b; 10] }
    }

    #[test]
    fn undo_and_redo_walk_the_edits_back_and_forth_and_a_new_edit_drops_the_redo() {
        let mut h = History::default();
        assert_eq!(h.undo(snap("now", 9)), None);
        h.push(snap("pour", 0)); // world 0, then a pour made world 1
        h.push(snap("dig", 1)); // then a dig made world 2
        assert_eq!((h.undo_len(), h.redo_len(), h.next_undo()), (2, 0, Some("dig")));
        let back = h.undo(snap("", 2)).unwrap();
        assert_eq!(back.bytes, vec![1; 10]);
        let back = h.undo(snap("", 1)).unwrap();
        assert_eq!(back.bytes, vec![0; 10]);
        assert_eq!((h.undo_len(), h.redo_len()), (0, 2));
        let forward = h.redo(snap("", 0)).unwrap();
        assert_eq!((forward.bytes, forward.what), (vec![1; 10], "pour"));
        assert_eq!(h.next_undo(), Some("pour"));
        h.push(snap("rock", 1));
        assert_eq!((h.undo_len(), h.redo_len()), (2, 0), "a new edit drops what could be redone");
        assert_eq!(h.bytes(), 20);
    }

    #[test]
    fn at_most_the_undo_depth_is_kept_the_oldest_dropped() {
        let mut h = History::default();
        for i in 0..UNDO_DEPTH + 5 {
            h.push(snap("pour", i as u8));
        }
        assert_eq!(h.undo_len(), UNDO_DEPTH);
        let mut last = None;
        while let Some(s) = h.undo(snap("", 0)) {
            last = Some(s);
        }
        assert_eq!(last.unwrap().bytes, vec![5; 10], "the five oldest were dropped");
        assert_eq!(h.redo_len(), UNDO_DEPTH);
        assert!(h.bytes() <= UNDO_DEPTH * 10);
    }
}
