//! The planner's objective: a joint plan played forward with the core's
//! step rules, failure-free, plus the expected cost of this step's random
//! move failures for every boat at every step.

use protocol::{Cell, Move};

use crate::no_heap::baseline::greedy_moves;
use crate::no_heap::capacity::MAX_BOATS;
use crate::no_heap::world::reward::{COLLISION_PENALTY, ILLEGAL_MOVE_PENALTY, travel_reward};
use crate::no_heap::world::step::{self, Boat, marks};
use crate::no_heap::world::{Map, VisitState};

/// The most steps a plan looks ahead.
pub const MAX_HORIZON: usize = 64;

/// One move per boat per step ahead: `moves[k][i]` is boat `i`'s move at
/// step `t + k`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Plan {
    pub moves: [[Move; MAX_BOATS]; MAX_HORIZON],
    /// Steps planned (≤ [`MAX_HORIZON`]).
    pub len: usize,
}

impl Plan {
    pub const fn empty() -> Plan {
        Plan {
            moves: [[Move::Stay; MAX_BOATS]; MAX_HORIZON],
            len: 0,
        }
    }
}

/// Which moves a rollout decides as it goes (and writes into the plan)
/// instead of reading them from it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tail {
    /// Every move comes from the plan.
    None,
    /// From step `from` on, the whole fleet plays the greedy rule.
    Fleet { from: usize },
    /// From step `from` on, boat `boat` plays greedy around the others'
    /// planned moves.
    Boat { boat: usize, from: usize },
}

/// The state a plan starts from.
#[derive(Debug, Clone, Copy)]
pub struct Start<'a> {
    pub map: &'a Map,
    pub visits: &'a VisitState,
    pub t: u32,
    pub boats: &'a [Boat],
    /// Probability that a commanded move fails into a random one.
    pub failure_probability: f32,
}

/// Plays `plan` from `start` (deciding the [`Tail`]'s moves into it) and
/// returns its objective: the fleet's reward over the plan, each step's
/// failure-free reward weighted by 1 − p plus p times the mean reward of
/// the 8 random moves each boat may execute instead. `visits` is scratch,
/// overwritten.
pub fn play(start: &Start<'_>, plan: &mut Plan, tail: Tail, visits: &mut VisitState) -> f32 {
    play_discounted(start, plan, tail, 1.0, visits)
}

/// [`play`], step `k`'s reward weighted by `discount`^k: the far steps of
/// a plan, which the fleet's random moves make less likely to happen as
/// planned, count less.
pub fn play_discounted(
    start: &Start<'_>,
    plan: &mut Plan,
    tail: Tail,
    discount: f32,
    visits: &mut VisitState,
) -> f32 {
    let n = start.boats.len().min(MAX_BOATS);
    let map = start.map;
    visits.clone_from(start.visits);
    let mut boats = [Boat {
        cell: Cell::new(0, 0),
        battery: None,
        dead: true,
    }; MAX_BOATS];
    boats[..n].copy_from_slice(&start.boats[..n]);
    let p = start.failure_probability;
    let mut total = 0.0f32;
    let mut weight = 1.0f32;
    for k in 0..plan.len {
        let t = start.t.saturating_add(k as u32);
        match tail {
            Tail::Fleet { from } if k >= from => {
                let marks = marks(&boats[..n]);
                greedy_moves(map, visits, t, &marks[..n], &mut plan.moves[k][..n]);
            }
            Tail::Boat { boat, from } if k >= from && boat < n => {
                plan.moves[k][boat] =
                    greedy_around(map, visits, t, &boats[..n], &plan.moves[k], boat);
            }
            _ => {}
        }
        let before = boats;
        let out = step::step(map, visits, t, &mut boats[..n], &plan.moves[k][..n]);
        for i in 0..n {
            if before[i].dead {
                continue;
            }
            let planned = out.rewards[i];
            if p <= 0.0 {
                total += weight * planned;
                continue;
            }
            let mut failed = 0.0f32;
            for m in Move::ACTIONS {
                failed += if m == plan.moves[k][i] {
                    planned
                } else {
                    random_move_reward(map, visits, t, &before[..n], &boats[..n], i, m)
                };
            }
            total += weight * ((1.0 - p) * planned + p * failed / 8.0);
        }
        weight *= discount;
    }
    total
}

/// What boat `i` earns if it executes `m` instead of its plan, the others
/// doing as planned: −5 off the water or into a cell another boat ends the
/// step in (or leaves towards `i`'s cell), else the travel reward. Uses
/// the visits after the planned step: the cell it reaches was not sampled
/// in it (another boat would be there).
fn random_move_reward(
    map: &Map,
    visits: &VisitState,
    t: u32,
    before: &[Boat],
    after: &[Boat],
    i: usize,
    m: Move,
) -> f32 {
    let Some(to) = map.target(before[i].cell, m) else {
        return ILLEGAL_MOVE_PENALTY;
    };
    let hits = (0..before.len()).any(|j| {
        j != i && (after[j].cell == to || (before[j].cell == to && after[j].cell == before[i].cell))
    });
    if hits {
        return COLLISION_PENALTY;
    }
    map.index(to).map_or(ILLEGAL_MOVE_PENALTY, |index| {
        travel_reward(map, visits, index, t, m)
    })
}

/// Boat `boat`'s greedy move with every other boat's move fixed: the best
/// immediate reward among moves into no cell another boat is in or heads
/// for (`Stay` if none; a dead boat stays).
fn greedy_around(
    map: &Map,
    visits: &VisitState,
    t: u32,
    boats: &[Boat],
    moves: &[Move; MAX_BOATS],
    boat: usize,
) -> Move {
    let me = boats[boat];
    if me.dead {
        return Move::Stay;
    }
    let mut best: Option<(f32, Move)> = None;
    for m in Move::ACTIONS {
        let Some(to) = map.target(me.cell, m) else {
            continue;
        };
        let taken = boats.iter().enumerate().any(|(j, b)| {
            j != boat
                && (b.cell == to || (!b.dead && b.cell.moved(moves[j]).is_some_and(|c| c == to)))
        });
        if taken {
            continue;
        }
        let Some(index) = map.index(to) else {
            continue;
        };
        let value = travel_reward(map, visits, index, t, m);
        if best.is_none_or(|(v, _)| value > v) {
            best = Some((value, m));
        }
    }
    best.map_or(Move::Stay, |(_, m)| m)
}
