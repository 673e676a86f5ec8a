//! One step of the lake's rules, written once: legality, collision rounds,
//! reward, sampling and battery. The simulator's ground truth draws the
//! move failures and calls [`step`]; a boat's planner calls it to play the
//! fleet forward. No heap; at most [`MAX_BOATS`] boats.
//!
//! Given the moves the boats *execute* (after any failure):
//! 1. a move onto land or off the grid is illegal: the boat stays, −5;
//! 2. collisions, resolved in rounds until no new one appears: two boats
//!    with the same target (both stay, −5 each), two boats swapping cells
//!    (both stay, −5 each), a boat moving into the cell of a boat that
//!    stays (the mover stays, −5);
//! 3. a boat that travelled earns eq. (6) at its new cell (state before
//!    this step's visits), −0.1 more for a diagonal; a boat that stays by
//!    command earns 0; a dead boat earns 0 and does not move;
//! 4. every live boat samples its cell (idleness 0, importance −20 %);
//! 5. batteries: each step costs a live boat one move; at zero it is dead
//!    for good and an obstacle.

use protocol::{Cell, Move};

use crate::no_heap::capacity::MAX_BOATS;
use crate::no_heap::world::reward::{COLLISION_PENALTY, ILLEGAL_MOVE_PENALTY, travel_reward};
use crate::no_heap::world::{BoatMark, Map, VisitState};

/// The kinds of collision of the rules.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub enum CollisionKind {
    SameTarget,
    Swap,
    IntoStayer,
}

/// What happened to one boat in one step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BoatEvents {
    /// The commanded move failed into a random one (the caller's draw: the
    /// rules only see executed moves, and leave it `false`).
    pub failed: bool,
    /// The executed move would have left the lake.
    pub illegal: bool,
    pub collision: Option<CollisionKind>,
    /// The battery ended this step.
    pub died: bool,
}

/// The result of one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome {
    pub rewards: [f32; MAX_BOATS],
    pub events: [BoatEvents; MAX_BOATS],
    /// The move each boat executed and travelled (`Stay` when it did not
    /// travel: dead, illegal, collided or commanded to stay).
    pub travelled: [Move; MAX_BOATS],
}

/// One boat as the rules see it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Boat {
    pub cell: Cell,
    /// Moves left; `None` when batteries are off.
    pub battery: Option<u32>,
    pub dead: bool,
}

impl Boat {
    /// How the observation paints it.
    pub fn mark(&self) -> BoatMark {
        BoatMark {
            cell: self.cell,
            dead: self.dead,
        }
    }
}

/// The boats as the observation (and the greedy rule) sees them; entries
/// past `boats` are dead marks off the grid.
pub fn marks(boats: &[Boat]) -> [BoatMark; MAX_BOATS] {
    let mut marks = [BoatMark {
        cell: Cell::new(u8::MAX, u8::MAX),
        dead: true,
    }; MAX_BOATS];
    for (m, b) in marks.iter_mut().zip(boats) {
        *m = b.mark();
    }
    marks
}

/// Plays step `t` → `t + 1`: boat `i` executes `executed[i]` (ignored for
/// a dead boat; missing entries are `Stay`). Moves the boats, records
/// their samples in `visits` at `t + 1` and spends their batteries. Boats
/// beyond [`MAX_BOATS`] are left as they are.
pub fn step(
    map: &Map,
    visits: &mut VisitState,
    t: u32,
    boats: &mut [Boat],
    executed: &[Move],
) -> StepOutcome {
    let n = boats.len().min(MAX_BOATS);
    let boats = &mut boats[..n];
    let mut out = StepOutcome {
        rewards: [0.0; MAX_BOATS],
        events: [BoatEvents::default(); MAX_BOATS],
        travelled: [Move::Stay; MAX_BOATS],
    };
    let mut target = [Cell::new(0, 0); MAX_BOATS];
    let mut moving = [false; MAX_BOATS];
    let mv = |i: usize| executed.get(i).copied().unwrap_or(Move::Stay);

    // 1: legality.
    for (i, boat) in boats.iter().enumerate() {
        target[i] = boat.cell;
        if boat.dead || mv(i) == Move::Stay {
            continue;
        }
        match map.target(boat.cell, mv(i)) {
            Some(to) => {
                target[i] = to;
                moving[i] = true;
            }
            None => {
                out.events[i].illegal = true;
                out.rewards[i] = ILLEGAL_MOVE_PENALTY;
            }
        }
    }

    // 2: collisions, until no new stayer appears.
    loop {
        let mut stops = [None::<CollisionKind>; MAX_BOATS];
        for i in (0..n).filter(|&i| moving[i]) {
            for j in (0..n).filter(|&j| j != i) {
                let (b_i, b_j) = (boats[i].cell, boats[j].cell);
                let kind = if moving[j] && target[j] == target[i] {
                    Some(CollisionKind::SameTarget)
                } else if moving[j] && target[i] == b_j && target[j] == b_i {
                    Some(CollisionKind::Swap)
                } else if !moving[j] && target[i] == b_j {
                    Some(CollisionKind::IntoStayer)
                } else {
                    None
                };
                if kind.is_some() && stops[i].is_none() {
                    stops[i] = kind;
                }
            }
        }
        if stops.iter().all(Option::is_none) {
            break;
        }
        for i in 0..n {
            if let Some(kind) = stops[i] {
                moving[i] = false;
                target[i] = boats[i].cell;
                out.events[i].collision = Some(kind);
                out.rewards[i] = COLLISION_PENALTY;
            }
        }
    }

    // 3: rewards of travel, from the state before this step's visits.
    for i in (0..n).filter(|&i| moving[i]) {
        if let Some(index) = map.index(target[i]) {
            out.rewards[i] = travel_reward(map, visits, index, t, mv(i));
        }
        out.travelled[i] = mv(i);
    }

    // 4–5: move, sample, spend battery.
    let now = t.saturating_add(1);
    for (i, boat) in boats.iter_mut().enumerate() {
        if boat.dead {
            continue;
        }
        boat.cell = target[i];
        if let Some(index) = map.index(boat.cell) {
            visits.visit(index, now);
        }
        if let Some(moves_left) = boat.battery.as_mut() {
            *moves_left = moves_left.saturating_sub(1);
            if *moves_left == 0 {
                boat.dead = true;
                out.events[i].died = true;
            }
        }
    }
    out
}
