//! What a boat decides with: the shared network when it has a usable one,
//! otherwise a fallback from the core (lawn mower or greedy), never nothing.
//!
//! A model that is missing, corrupt or refused by the contract gives a
//! [`Pilot`] without a network; a network that fails on one step gives that
//! step to the fallback. Either way the caller learns it from the
//! [`Decision`] and reports it; the boat keeps patrolling.

use protocol::Move;

use crate::no_heap::baseline::{LawnMower, deconflict, greedy_scores};
use crate::no_heap::capacity::{MAX_BOATS, MAX_CELLS};
use crate::no_heap::planner::{
    FirstStepMask, PlanReport, PlanRequest, Planner, PlannerConfig, Start,
};
use crate::no_heap::policy::{Policy, QRow};
use crate::no_heap::world::observation::{View, observation_len, write_observation};
use crate::no_heap::world::step::Boat;
use crate::no_heap::world::{BoatMark, Map, VisitState};

/// The fleet as the deciding boat knows it at the decision deadline.
#[derive(Debug, Clone, Copy)]
pub struct Situation<'a> {
    pub map: &'a Map,
    pub visits: &'a VisitState,
    /// The step about to be decided.
    pub t: u32,
    /// Every boat, by id.
    pub boats: &'a [BoatMark],
    /// Cells one boat must not move into (a boat deciding with peers it
    /// has not heard from: where they may be). `None`: no restriction.
    pub avoid: Option<Avoid<'a>>,
}

/// Cells (by index) boat `boat` must not move into this step.
#[derive(Debug, Clone, Copy)]
pub struct Avoid<'a> {
    pub boat: usize,
    pub cells: &'a [bool; MAX_CELLS],
}

impl Avoid<'_> {
    /// Sets the scores of the moves into avoided cells to NaN (never chosen).
    fn mask(&self, map: &Map, boats: &[BoatMark], scores: &mut [QRow]) {
        let (Some(boat), Some(row)) = (boats.get(self.boat), scores.get_mut(self.boat)) else {
            return;
        };
        for (a, m) in Move::ACTIONS.into_iter().enumerate() {
            if let Some(i) = map.target(boat.cell, m).and_then(|c| map.index(c))
                && self.cells[i]
            {
                row[a] = f32::NAN;
            }
        }
    }

    fn blocks(&self, map: &Map, boats: &[BoatMark], m: Move) -> bool {
        boats
            .get(self.boat)
            .and_then(|b| map.target(b.cell, m))
            .and_then(|c| map.index(c))
            .is_some_and(|i| self.cells[i])
    }
}

/// The non-learned policy a boat patrols on without a usable network.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FallbackKind {
    /// The paper's lawn-mower sweeps, planned from where the boats are when
    /// the fallback takes over.
    LawnMower,
    /// The best immediate reward, deconflicted.
    Greedy,
}

impl FallbackKind {
    /// The fallback a name says: `lawnmower` (also `lawn-mower`, `lmt`) or
    /// `greedy`; the one place a fallback's name is read.
    pub fn from_name(name: &str) -> Option<FallbackKind> {
        match name {
            "lawnmower" | "lawn-mower" | "lmt" => Some(FallbackKind::LawnMower),
            "greedy" => Some(FallbackKind::Greedy),
            _ => None,
        }
    }

    pub const fn name(self) -> &'static str {
        match self {
            FallbackKind::LawnMower => "lawnmower",
            FallbackKind::Greedy => "greedy",
        }
    }
}

/// What the planner needs besides the [`Situation`].
#[derive(Debug, Clone, Copy)]
pub struct Lookahead<'a> {
    /// Steps left in the mission, this one included.
    pub steps_left: u32,
    /// Moves each boat's battery still allows (`None`: no monitor, or not
    /// known); an empty slice: none known.
    pub batteries: &'a [Option<u32>],
}

/// Who took a decision.
#[derive(Debug, PartialEq)]
pub enum Decision<E> {
    /// The fleet planner: its objective, budget used, warm start and
    /// whether the clock stopped it (then its better warm start decided).
    /// `network_error`: the network, asked for a warm start, failed (the
    /// planner then started from greedy alone).
    Planner {
        report: PlanReport,
        network_error: Option<E>,
    },
    /// The network's Q-values, through the conflict rule.
    Network,
    /// The fallback: the pilot has no network.
    Fallback(FallbackKind),
    /// The fallback, because the network failed on this step.
    NetworkFailed { fallback: FallbackKind, error: E },
}

/// Decides every boat's move from a [`Situation`].
#[derive(Clone)]
pub struct Pilot<P> {
    network: Option<P>,
    fallback: FallbackKind,
    lawn_mower: Option<LawnMower>,
    /// The fleet planner and the mission's seed.
    planner: Option<(Planner, u64)>,
}

impl<P> core::fmt::Debug for Pilot<P> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Pilot")
            .field("network", &self.network.is_some())
            .field("fallback", &self.fallback)
            .field("planner", &self.planner.as_ref().map(|p| *p.0.config()))
            .finish_non_exhaustive()
    }
}

impl<P: Policy> Pilot<P> {
    /// A pilot flying `network`, with `fallback` for the steps it fails.
    pub fn network(network: P, fallback: FallbackKind) -> Pilot<P> {
        Pilot {
            network: Some(network),
            fallback,
            lawn_mower: None,
            planner: None,
        }
    }

    /// A pilot without a network.
    pub fn fallback_only(fallback: FallbackKind) -> Pilot<P> {
        Pilot {
            network: None,
            fallback,
            lawn_mower: None,
            planner: None,
        }
    }

    /// This pilot with the fleet planner deciding ([`Pilot::decide_ahead`]),
    /// seeded with the mission's `seed` (the same on every boat).
    pub fn with_planner(mut self, config: PlannerConfig, seed: u64) -> Pilot<P> {
        self.set_planner(config, seed);
        self
    }

    /// Replaces the planner (and its seed): a new mission.
    pub fn set_planner(&mut self, config: PlannerConfig, seed: u64) {
        self.planner = Some((Planner::new(config), seed));
    }

    pub fn planner_config(&self) -> Option<&PlannerConfig> {
        self.planner.as_ref().map(|p| p.0.config())
    }

    /// One move per boat from the fleet planner when there is one (else as
    /// [`Pilot::decide`]). With a network, the network's joint move (under
    /// the careful rule and the conflict rule) is offered as a second warm
    /// start. `out_of_time` is the wall-clock cap: once it says yes the
    /// planner stops and its better warm start decides (`timed_out`); the
    /// caller then applies the careful rule ([`Pilot::decide_fallback`]
    /// with every peer's next cells avoided).
    pub fn decide_ahead(
        &mut self,
        s: &Situation<'_>,
        ahead: &Lookahead<'_>,
        scratch: &mut [f32],
        out: &mut [Move],
        out_of_time: &mut dyn FnMut() -> bool,
    ) -> Decision<PilotError<P::Error>> {
        let Some((planner, seed)) = self.planner.as_mut() else {
            return self.decide(s, scratch, out);
        };
        let n = out.len().min(s.boats.len()).min(MAX_BOATS);
        let mut offered = [Move::Stay; MAX_BOATS];
        let mut network_error = None;
        let first = match self.network.as_mut() {
            Some(network) => match Self::network_moves(network, s, scratch, &mut offered[..n]) {
                Ok(()) => Some(&offered[..n]),
                Err(error) => {
                    network_error = Some(error);
                    None
                }
            },
            None => None,
        };
        let mut boats = [Boat {
            cell: protocol::Cell::new(0, 0),
            battery: None,
            dead: true,
        }; MAX_BOATS];
        for (i, (b, m)) in boats.iter_mut().zip(&s.boats[..n]).enumerate() {
            *b = Boat {
                cell: m.cell,
                battery: ahead.batteries.get(i).copied().flatten(),
                dead: m.dead,
            };
        }
        let start = Start {
            map: s.map,
            visits: s.visits,
            t: s.t,
            boats: &boats[..n],
            failure_probability: planner.config().failure_probability,
        };
        let mask = s.avoid.map(|a| FirstStepMask {
            boat: a.boat,
            cells: a.cells,
        });
        let request = PlanRequest {
            steps_left: ahead.steps_left,
            mask,
            seed: *seed,
            first,
            // Nothing of the last step: boats that once disagreed must
            // plan alike again on equal views.
            carried: None,
        };
        let report = planner.plan(&start, &request, out_of_time, &mut out[..n]);
        Decision::Planner {
            report,
            network_error,
        }
    }

    /// The boats the network commands (`None` without a network).
    pub fn network_agents(&self) -> Option<usize> {
        self.network.as_ref().map(Policy::agents)
    }

    pub fn has_network(&self) -> bool {
        self.network.is_some()
    }

    pub fn fallback_kind(&self) -> FallbackKind {
        self.fallback
    }

    /// The scratch length [`Pilot::decide`] needs for `map`: one image, or
    /// one per boat for a network with the per-boat layout.
    pub fn scratch_len(&self, map: &Map) -> usize {
        self.network
            .as_ref()
            .map_or(0, |n| n.observation_len())
            .max(observation_len(map))
    }

    /// One move per boat into `out` (`out.len() == s.boats.len()`), using
    /// `scratch` (at least [`Pilot::scratch_len`] values) for the
    /// observation. Never allocates.
    pub fn decide(
        &mut self,
        s: &Situation<'_>,
        scratch: &mut [f32],
        out: &mut [Move],
    ) -> Decision<PilotError<P::Error>> {
        let n = out.len().min(s.boats.len()).min(MAX_BOATS);
        let out = &mut out[..n];
        let boats = &s.boats[..n];
        let Some(network) = self.network.as_mut() else {
            self.decide_fallback(s, boats, out);
            return Decision::Fallback(self.fallback);
        };
        match Self::network_moves(network, s, scratch, out) {
            Ok(()) => Decision::Network,
            Err(error) => {
                self.decide_fallback(s, boats, out);
                Decision::NetworkFailed {
                    fallback: self.fallback,
                    error,
                }
            }
        }
    }

    /// The network's joint move into `out` (one per boat of `s`): its
    /// Q-values, the careful rule's mask, then the conflict rule.
    fn network_moves(
        network: &mut P,
        s: &Situation<'_>,
        scratch: &mut [f32],
        out: &mut [Move],
    ) -> Result<(), PilotError<P::Error>> {
        let n = out.len();
        let boats = &s.boats[..n];
        let mut q = Self::run_network(network, s, boats, scratch)?;
        if let Some(avoid) = s.avoid {
            avoid.mask(s.map, boats, &mut q[..n]);
        }
        deconflict(s.map, boats, &q[..n], out);
        Ok(())
    }

    fn run_network(
        network: &mut P,
        s: &Situation<'_>,
        boats: &[BoatMark],
        scratch: &mut [f32],
    ) -> Result<[QRow; MAX_BOATS], PilotError<P::Error>> {
        let one = observation_len(s.map);
        let want = network.observation_len();
        if network.agents() != boats.len() {
            return Err(PilotError::Fleet {
                network: network.agents(),
                boats: boats.len(),
            });
        }
        if scratch.len() < want {
            return Err(PilotError::Scratch {
                needed: want,
                found: scratch.len(),
            });
        }
        let observation = &mut scratch[..want];
        if !write_network_observation(s, boats, observation) {
            return Err(PilotError::Scratch {
                needed: want,
                found: one,
            });
        }
        let mut q = [[0.0f32; 8]; MAX_BOATS];
        network
            .q_values(observation, &mut q[..boats.len()])
            .map_err(PilotError::Network)?;
        Ok(q)
    }

    /// The fallback's moves for `s` (its `avoid` obeyed), as when the
    /// pilot has no network.
    pub fn decide_fallback(&mut self, s: &Situation<'_>, boats: &[BoatMark], out: &mut [Move]) {
        let map = s.map;
        match self.fallback {
            FallbackKind::Greedy => {
                let mut scores = [[f32::NAN; 8]; MAX_BOATS];
                let n = boats.len();
                greedy_scores(map, s.visits, s.t, boats, &mut scores[..n]);
                if let Some(avoid) = s.avoid {
                    avoid.mask(map, boats, &mut scores[..n]);
                }
                deconflict(map, boats, &scores[..n], out);
            }
            FallbackKind::LawnMower => {
                let plan = self.lawn_mower.get_or_insert_with(|| {
                    let mut starts = heapless::Vec::<protocol::Cell, MAX_BOATS>::new();
                    for b in boats {
                        // `boats` has at most MAX_BOATS entries (see decide).
                        let _ = starts.push(b.cell);
                    }
                    LawnMower::new(map, &starts)
                });
                plan.next_moves(map, boats, out);
                if let Some(avoid) = s.avoid
                    && let Some(m) = out.get_mut(avoid.boat)
                    && avoid.blocks(map, boats, *m)
                {
                    *m = Move::Stay;
                }
            }
        }
    }
}

/// Writes the observation a network with `out.len()` inputs expects: one
/// shared image, or one ego image per boat (the per-boat layout). Returns
/// `false` (and writes nothing) for any other length.
pub fn write_network_observation(s: &Situation<'_>, boats: &[BoatMark], out: &mut [f32]) -> bool {
    let one = observation_len(s.map);
    if out.len() == one {
        write_observation(s.map, s.visits, s.t, boats, View::Shared, out).is_some()
    } else if one > 0 && out.len() == one * boats.len() {
        for (i, image) in out.chunks_exact_mut(one).enumerate() {
            write_observation(s.map, s.visits, s.t, boats, View::Ego(i), image);
        }
        true
    } else {
        false
    }
}

/// Why the network could not decide a step.
#[derive(Debug, PartialEq)]
pub enum PilotError<E> {
    /// The network commands another number of boats than the fleet has.
    Fleet { network: usize, boats: usize },
    /// The observation does not fit the scratch buffer or the network.
    Scratch { needed: usize, found: usize },
    /// The network itself failed.
    Network(E),
}

impl<E: core::fmt::Display> core::fmt::Display for PilotError<E> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            PilotError::Fleet { network, boats } => {
                write!(
                    f,
                    "the network commands {network} boats, the fleet has {boats}"
                )
            }
            PilotError::Scratch { needed, found } => {
                write!(f, "observation needs {needed} values, have {found}")
            }
            PilotError::Network(e) => write!(f, "{e}"),
        }
    }
}
