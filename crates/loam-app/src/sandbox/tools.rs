//! The sandbox's tools: pouring or digging sand around a point as brush strokes
//! ([`loam_core::Stroke`], applied on the GPU by `loam.brush` and on the host's
//! copy of the mass by its CPU port, with the mass each edit moves counted exactly); making or
//! clearing a ball of rock; placing a source of sand; and [`ToolState`], which turns a held
//! mouse button into edits at a steady rate whether or not the mouse moves.

use web_time::{Duration, Instant};

use glam::Vec3;
use loam_core::Stroke;
#[cfg(test)]
use loam_core::State;

use super::{Tool, SOURCE_RADIUS};

/// Held time that one dose of the brush stands for: a held button pours or digs ten doses a
/// second, each at the brush strength.
pub const TOOL_PERIOD: Duration = Duration::from_millis(100);
/// Most held time one edit makes up for, when edits had to wait (for a batch of steps to land).
pub const MAX_CATCH_UP: Duration = Duration::from_millis(500);

/// The brush the panel sets.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Brush {
    /// The tool (Orbit makes no edits).
    pub tool: Tool,
    /// Radius, voxels (of the sand brush and of the rock's ball).
    pub radius: f32,
    /// Capacity added or removed at the centre per [`TOOL_PERIOD`] held.
    pub strength: f32,
    /// The tool's opposite (Shift held): Pour digs, Dig pours, Rock clears rock.
    pub invert: bool,
    /// A cube of half side `radius` rather than a sphere of that radius.
    pub cube: bool,
}

/// What the held tool does to the world now.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Action {
    /// A brush stroke of sand.
    Brush(Edit),
    /// Rock made (`add`) or cleared in a ball.
    Rock {
        /// Its centre, voxels.
        centre: Vec3,
        /// Its radius, voxels.
        radius: f32,
        /// Make rock (true) or clear it.
        add: bool,
        /// A cube of half side `radius` rather than a ball.
        cube: bool,
    },
    /// A source placed, a sphere of [`SOURCE_RADIUS`] about `centre`.
    Source {
        /// Its centre, voxels.
        centre: Vec3,
    },
}

impl Action {
    /// The brush stroke, when the action is one.
    #[cfg(test)]
    pub fn brush(self) -> Option<Edit> {
        match self {
            Self::Brush(e) => Some(e),
            _ => None,
        }
    }
}

/// One edit of the state: `amount` of capacity (at the centre, less towards the rim) poured or
/// dug within `radius` of `centre`.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Edit {
    /// True to pour, false to dig.
    pub pour: bool,
    /// Brush centre, voxels.
    pub centre: Vec3,
    /// Brush radius, voxels.
    pub radius: f32,
    /// Capacity at the centre.
    pub amount: f32,
    /// A cube of half side `radius` rather than a sphere.
    pub cube: bool,
}

/// The mass one edit moved, units.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub struct Moved {
    /// Added by pouring.
    pub poured: u64,
    /// Removed by digging.
    pub dug: u64,
}

/// A point a little above the soil at `hit` for a ball of radius `r`, kept inside a grid
/// `height` voxels high.
fn above(hit: Vec3, r: f32, height: u32) -> Vec3 {
    let top = height as f32 - 1.0;
    Vec3::new(hit.x, (hit.y + r + 1.5).min(top - r.min(top * 0.5)), hit.z)
}

impl Edit {
    /// What a brush does at `hit`, the soil point under the cursor, for `doses` doses, in a
    /// grid `height` voxels high. Sand is poured from a little above the soil (kept inside the
    /// grid); digging is centred on the soil, and so is the rock's ball; a source is placed
    /// above the soil, as sand is poured.
    pub fn at(brush: Brush, hit: Vec3, doses: f32, height: u32) -> Option<Action> {
        let r = brush.radius;
        let amount = brush.strength * doses;
        let cube = brush.cube;
        let pour = Self { pour: true, centre: above(hit, r, height), radius: r, amount, cube };
        let dig = Self { pour: false, centre: hit, radius: r, amount, cube };
        match (brush.tool, brush.invert) {
            (Tool::Orbit | Tool::Body, _) => None,
            (Tool::Pour, false) | (Tool::Dig, true) => Some(Action::Brush(pour)),
            (Tool::Dig, false) | (Tool::Pour, true) => Some(Action::Brush(dig)),
            (Tool::Rock, invert) => Some(Action::Rock { centre: hit, radius: r, add: !invert, cube }),
            (Tool::Source, _) => Some(Action::Source { centre: above(hit, SOURCE_RADIUS, height) }),
        }
    }

    /// The edit as a brush stroke on a grid of `size` (`None` when it misses the grid or its
    /// brush is out of range).
    pub fn stroke(&self, size: [u32; 3]) -> Option<Stroke> {
        let shape = if self.cube { Stroke::cube } else { Stroke::sphere };
        shape(size, self.centre.to_array(), self.radius, self.amount, self.pour).ok().flatten()
    }

    /// Applies the edit to `state` (what `loam.brush` does on the GPU); returns the mass it
    /// moved, exactly.
    #[cfg(test)]
    pub fn apply(&self, state: &mut State) -> Moved {
        let Some(stroke) = self.stroke(state.size()) else { return Moved::default() };
        let m = loam_core::cpu::brush::brush(&stroke, state);
        Moved { poured: m.poured, dug: m.dug }
    }
}

/// The left button's tool over time, without a window: the held time since the last edit is
/// owed to the state, and [`ToolState::tick`] turns it into an edit of that many doses. Pressing
/// owes one dose at once (a click pours one); the cursor only decides where an edit lands.
#[derive(Clone, Debug, Default)]
pub struct ToolState {
    held: Option<Held>,
    /// A press let go before any edit was made (a quick click): its dose is still owed once.
    click: Option<Held>,
}

#[derive(Copy, Clone, Debug)]
struct Held {
    /// When the held time was last counted.
    counted: Instant,
    /// Held time not yet turned into an edit.
    owed: Duration,
    /// An edit was made during this press.
    edited: bool,
}

impl ToolState {
    /// The button went down at `now`.
    pub fn press(&mut self, now: Instant) {
        self.held = Some(Held { counted: now, owed: TOOL_PERIOD, edited: false });
        self.click = None;
    }

    /// The button went up: nothing more is owed.
    pub fn release(&mut self) {
        // A click shorter than a tick still makes its one edit, on the next tick.
        self.click = self.held.take().filter(|h| !h.edited);
    }

    /// Drops the dose a quick click still owes (the tool that would make it does not).
    pub fn forget_click(&mut self) {
        self.click = None;
    }

    /// Whether the button is held.
    pub fn is_held(&self) -> bool {
        self.held.is_some()
    }

    /// Counts the held time up to `now`; when at least one dose is owed and the cursor is over
    /// the soil (`hit`), returns the action for the doses owed (at most [`MAX_CATCH_UP`] worth)
    /// and starts owing again. `None` with the button up, with nothing over the soil, or under a
    /// dose owed. Call it when an edit can be applied right away.
    pub fn tick(&mut self, now: Instant, brush: Brush, hit: Option<Vec3>, height: u32) -> Option<Action> {
        if self.held.is_none() {
            let click = self.click.take()?;
            return Edit::at(brush, hit?, click.owed.as_nanos() as f32 / TOOL_PERIOD.as_nanos() as f32, height);
        }
        let held = self.held.as_mut()?;
        held.owed += now.saturating_duration_since(held.counted);
        held.counted = now;
        held.owed = held.owed.min(MAX_CATCH_UP);
        if held.owed < TOOL_PERIOD {
            return None;
        }
        let edit = Edit::at(brush, hit?, held.owed.as_nanos() as f32 / TOOL_PERIOD.as_nanos() as f32, height)?;
        held.owed = Duration::ZERO;
        held.edited = true;
        Some(edit)
    }
}

/// Adds up to `amount` of capacity to each voxel within `radius` of `centre` (less towards
/// the rim), never filling a voxel beyond its capacity. New soil starts at rest. Returns the
/// mass added, in mass units.
#[cfg(test)]
pub fn pour(state: &mut State, centre: Vec3, radius: f32, amount: f32) -> u64 {
    Edit { pour: true, centre, radius, amount, cube: false }.apply(state).poured
}

/// Removes up to `amount` of capacity from each voxel within `radius` of `centre` (less
/// towards the rim). Returns the mass removed, in mass units.
#[cfg(test)]
pub fn dig(state: &mut State, centre: Vec3, radius: f32, amount: f32) -> u64 {
    Edit { pour: false, centre, radius, amount, cube: false }.apply(state).dug
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use loam_core::units::MASS_ONE;

    /// A grid with `layers` full layers of soil at the bottom (shared with `pick`'s tests).
    pub(in crate::sandbox) fn floor(size: [u32; 3], layers: u32) -> State {
        let mut s = State::new(size).unwrap();
        s.add_box([0.0, 0.0, 0.0], [size[0] as f32 - 1.0, layers as f32 - 1.0, size[2] as f32 - 1.0], 1.0).unwrap();
        s
    }

    #[test]
    fn pour_and_dig_count_the_mass_they_move_exactly() {
        let mut s = floor([16, 16, 16], 4);
        let before = s.total_mass();
        let added = pour(&mut s, Vec3::new(8.0, 8.0, 8.0), 2.5, 0.5);
        assert!(added > 0);
        assert_eq!(s.total_mass(), before + added);
        assert!(s.mass.iter().all(|&m| m <= MASS_ONE), "pour never overfills");
        // Pouring into full soil adds nothing.
        assert_eq!(pour(&mut s, Vec3::new(8.0, 1.0, 8.0), 1.0, 1.0), 0);
        let removed = dig(&mut s, Vec3::new(8.0, 3.0, 8.0), 3.0, 1.0);
        assert!(removed > 0);
        assert_eq!(s.total_mass(), before + added - removed);
        // Digging where nothing is removes nothing; the brush clips to the grid.
        assert_eq!(dig(&mut State::new([4, 4, 4]).unwrap(), Vec3::new(2.0, 2.0, 2.0), 3.0, 1.0), 0);
        assert_eq!(pour(&mut s, Vec3::new(-50.0, 8.0, 8.0), 2.0, 1.0), 0);
    }

    const POUR: Brush = Brush { tool: Tool::Pour, radius: 3.0, strength: 0.04, invert: false, cube: false };
    const DIG: Brush = Brush { tool: Tool::Dig, radius: 3.0, strength: 0.04, invert: false, cube: false };

    /// Holds the button still over `hit` for `held`, ticking every `frame`, and applies the edits
    /// to `state`; returns the edits and the mass they moved.
    fn hold_still(state: &mut State, brush: Brush, hit: Vec3, held: Duration, frame: Duration) -> (Vec<Edit>, Moved) {
        let t0 = Instant::now();
        let mut tools = ToolState::default();
        tools.press(t0);
        let (mut edits, mut moved) = (Vec::new(), Moved::default());
        let mut t = Duration::ZERO;
        while t <= held {
            if let Some(e) = tools.tick(t0 + t, brush, Some(hit), state.size()[1]).and_then(Action::brush) {
                let m = e.apply(state);
                moved.poured += m.poured;
                moved.dug += m.dug;
                edits.push(e);
            }
            t += frame;
        }
        tools.release();
        // Released: nothing more, however long one waits.
        assert_eq!(tools.tick(t0 + held + Duration::from_secs(5), brush, Some(hit), state.size()[1]), None);
        (edits, moved)
    }

    #[test]
    fn a_button_held_still_pours_at_the_brush_strength_for_as_long_as_it_is_held() {
        let mut s = floor([32, 32, 32], 4);
        let before = s.total_mass();
        let hit = Vec3::new(16.0, 3.5, 16.0);
        let (edits, moved) = hold_still(&mut s, POUR, hit, Duration::from_secs(2), Duration::from_millis(50));
        // One dose on pressing, then one per 100 ms held: 1 + 20, each at the brush strength.
        assert_eq!(edits.len(), 21);
        assert!(edits.iter().all(|e| e.pour && e.amount == POUR.strength && e.centre == edits[0].centre));
        // Nothing fills up at 21 x 0.04, so each dose pours what the first one poured.
        let one = Edit::at(POUR, hit, 1.0, 32).and_then(Action::brush).unwrap().apply(&mut floor([32, 32, 32], 4)).poured;
        assert!(one > 0);
        assert_eq!(moved, Moved { poured: 21 * one, dug: 0 });
        assert_eq!(s.total_mass(), before + moved.poured);
    }

    #[test]
    fn a_button_held_still_digs_at_the_brush_strength_for_as_long_as_it_is_held() {
        let mut s = floor([32, 32, 32], 12);
        let before = s.total_mass();
        let hit = Vec3::new(16.0, 11.5, 16.0);
        let (edits, moved) = hold_still(&mut s, DIG, hit, Duration::from_secs(1), Duration::from_millis(50));
        assert_eq!(edits.len(), 11);
        let one = Edit::at(DIG, hit, 1.0, 32).and_then(Action::brush).unwrap().apply(&mut floor([32, 32, 32], 12)).dug;
        assert!(one > 0);
        assert_eq!(moved, Moved { poured: 0, dug: 11 * one });
        assert_eq!(s.total_mass(), before - moved.dug);
    }

    #[test]
    fn held_time_turns_into_doses_whatever_the_frame_rate_and_long_waits_are_capped() {
        // 60 frames a second for 3 s: 1 + 30 doses, give or take the one still owed.
        let mut s = floor([32, 32, 32], 4);
        let (edits, _) = hold_still(&mut s, POUR, Vec3::new(16.0, 3.5, 16.0), Duration::from_secs(3), Duration::from_micros(16_667));
        let doses: f32 = edits.iter().map(|e| e.amount / POUR.strength).sum();
        assert!((30.0..=31.0 + 1e-3).contains(&doses), "{doses} doses");
        // An edit that had to wait 3 s makes up for at most MAX_CATCH_UP.
        let (t0, mut tools) = (Instant::now(), ToolState::default());
        tools.press(t0);
        let hit = Some(Vec3::new(16.0, 3.5, 16.0));
        let amount = |a: Option<Action>| a.and_then(Action::brush).map(|e| e.amount);
        assert_eq!(amount(tools.tick(t0, POUR, hit, 32)), Some(POUR.strength));
        assert_eq!(tools.tick(t0 + Duration::from_millis(50), POUR, hit, 32), None);
        assert_eq!(amount(tools.tick(t0 + Duration::from_secs(3), POUR, hit, 32)), Some(5.0 * POUR.strength));
        // Off the soil, or with the Orbit tool: no edit.
        assert_eq!(tools.tick(t0 + Duration::from_secs(4), POUR, None, 32), None);
        assert_eq!(tools.tick(t0 + Duration::from_secs(5), Brush { tool: Tool::Orbit, ..POUR }, hit, 32), None);
        assert!(tools.is_held());
    }

    #[test]
    fn shift_turns_each_tool_into_its_opposite_and_rock_and_sources_land_where_they_should() {
        let hit = Vec3::new(16.0, 3.5, 16.0);
        let at = |tool, invert| Edit::at(Brush { tool, invert, ..POUR }, hit, 1.0, 32);
        let pour = at(Tool::Pour, false).and_then(Action::brush).unwrap();
        let dig = at(Tool::Dig, false).and_then(Action::brush).unwrap();
        assert!(pour.pour && !dig.pour && pour.centre.y > hit.y && dig.centre == hit);
        assert_eq!(at(Tool::Pour, true).and_then(Action::brush), Some(dig));
        assert_eq!(at(Tool::Dig, true).and_then(Action::brush), Some(pour));
        assert_eq!(at(Tool::Rock, false), Some(Action::Rock { centre: hit, radius: POUR.radius, add: true, cube: false }));
        assert_eq!(at(Tool::Rock, true), Some(Action::Rock { centre: hit, radius: POUR.radius, add: false, cube: false }));
        match at(Tool::Source, false) {
            Some(Action::Source { centre }) => assert!(centre.y - SOURCE_RADIUS > hit.y && centre.x == hit.x, "{centre}"),
            other => panic!("{other:?}"),
        }
        assert_eq!(at(Tool::Orbit, true), None);
    }

    #[test]
    fn a_cube_brush_reaches_the_corners_a_sphere_misses_and_counts_its_mass_alike() {
        let mut cubed = State::new([24, 16, 24]).unwrap();
        let mut round = cubed.clone();
        let centre = Vec3::new(12.0, 8.0, 12.0);
        let cube = Edit { pour: true, centre, radius: 3.0, amount: 1.0, cube: true };
        let sphere = Edit { cube: false, ..cube };
        let (c, r) = (cube.apply(&mut cubed).poured, sphere.apply(&mut round).poured);
        assert_eq!(cubed.total_mass(), c);
        assert_eq!(round.total_mass(), r);
        let corner = cubed.index([14, 10, 14]);
        assert!(cubed.mass[corner] > 0 && round.mass[corner] == 0, "the corner (2, 2, 2) from the centre");
        assert!(c > r, "a cube holds more than its inscribed ball ({c} against {r})");
        let rock = Edit::at(Brush { cube: true, tool: Tool::Rock, ..POUR }, centre, 1.0, 16);
        assert_eq!(rock, Some(Action::Rock { centre, radius: POUR.radius, add: true, cube: true }));
    }

    #[test]
    fn a_click_let_go_before_the_first_tick_still_makes_its_one_edit() {
        let hit = Some(Vec3::new(16.0, 3.5, 16.0));
        let (t0, mut tools) = (Instant::now(), ToolState::default());
        tools.press(t0);
        tools.release();
        assert!(!tools.is_held());
        let edit = tools.tick(t0 + Duration::from_millis(30), POUR, hit, 32).and_then(Action::brush);
        assert_eq!(edit.map(|e| e.amount), Some(POUR.strength), "one dose");
        assert_eq!(tools.tick(t0 + Duration::from_secs(1), POUR, hit, 32), None, "and only one");
        // A press that made its edit owes nothing after it is let go.
        tools.press(t0);
        assert!(tools.tick(t0, POUR, hit, 32).is_some());
        tools.release();
        assert_eq!(tools.tick(t0 + Duration::from_secs(1), POUR, hit, 32), None);
    }
}
