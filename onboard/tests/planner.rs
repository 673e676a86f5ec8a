//! The fleet planner: its objective worked by hand on a corridor lake
//! (travel rewards, the expected cost of a random move, a collision, a
//! battery that ends), a plan greedy cannot see, and the search's
//! promises: the same plan for the same view and seed, never worse than
//! its warm start, the warm start when the clock runs out, the careful
//! rule's mask obeyed, an offered first move (the network's) taken as
//! the warm start when it scores better, the same for a plan carried
//! from the step before (a teacher's option), and nothing carried from one
//! step to the next unless it is offered, and what each first move of a
//! boat is worth to the chosen plan (a teacher's richer labels).

mod common;

use onboard::no_heap::baseline::greedy_moves;
use onboard::no_heap::capacity::{MAX_BOATS, MAX_CELLS};
use onboard::no_heap::planner::{
    FirstStepMask, Plan, PlanRequest, Planner, PlannerConfig, Start, Tail, WarmStart, play,
    play_discounted,
};
use onboard::no_heap::world::step::{Boat, marks};
use onboard::no_heap::world::{Map, VisitState};
use onboard::protocol::{Cell, Move};

/// A 3×7 grid whose only water is row 1, columns 1..=5, with these
/// importances (west to east).
fn corridor(importance: [f32; 5]) -> Map {
    let mut mask = [0.0f32; 21];
    let mut imp = [0.0f32; 21];
    for (c, &v) in importance.iter().enumerate() {
        mask[7 + 1 + c] = 1.0;
        imp[7 + 1 + c] = v;
    }
    Map::new(
        3,
        7,
        &mask,
        &imp,
        &[Cell::new(1, 1), Cell::new(1, 5)],
        100.0,
    )
    .unwrap()
}

fn boat(row: u8, col: u8) -> Boat {
    Boat {
        cell: Cell::new(row, col),
        battery: None,
        dead: false,
    }
}

fn plan_of(steps: &[&[Move]]) -> Plan {
    let mut p = Plan::empty();
    p.len = steps.len();
    for (k, moves) in steps.iter().enumerate() {
        p.moves[k][..moves.len()].copy_from_slice(moves);
    }
    p
}

fn objective(map: &Map, boats: &[Boat], p: f32, steps: &[&[Move]]) -> f32 {
    let visits = VisitState::new(30);
    let start = Start {
        map,
        visits: &visits,
        t: 0,
        boats,
        failure_probability: p,
    };
    play(
        &start,
        &mut plan_of(steps),
        Tail::None,
        &mut VisitState::new(1),
    )
}

#[test]
fn the_objective_without_failures_is_the_travel_rewards() {
    let map = corridor([0.2, 0.5, 0.9, 0.4, 0.3]);
    // East twice from column 1: 0.5 then 0.9, both never visited.
    let r = objective(&map, &[boat(1, 1)], 0.0, &[&[Move::E], &[Move::E]]);
    assert!((r - 1.4).abs() < 1e-6, "{r}");
}

#[test]
fn a_discount_weighs_the_k_th_step_by_its_k_th_power() {
    let map = corridor([0.2, 0.5, 0.9, 0.4, 0.3]);
    let visits = VisitState::new(30);
    let boats = [boat(1, 1)];
    let start = Start {
        map: &map,
        visits: &visits,
        t: 0,
        boats: &boats,
        failure_probability: 0.0,
    };
    // East three times: 0.5 + 0.5 · 0.9 + 0.25 · 0.4 = 1.05.
    let r = play_discounted(
        &start,
        &mut plan_of(&[&[Move::E], &[Move::E], &[Move::E]]),
        Tail::None,
        0.5,
        &mut VisitState::new(1),
    );
    assert!((r - 1.05).abs() < 1e-6, "{r}");
}

#[test]
fn a_random_move_costs_its_expected_penalty() {
    let map = corridor([0.2, 0.5, 0.9, 0.4, 0.3]);
    // From the west end only E is on the water: with p = 0.5, half the
    // time the plan (0.5), half the time one of 8 moves: E (0.5) or one of
    // 7 moves onto land (−5 each): 0.25 + 0.5 · (0.5 − 35) / 8 = −1.90625.
    let r = objective(&map, &[boat(1, 1)], 0.5, &[&[Move::E]]);
    assert!((r + 1.906_25).abs() < 1e-6, "{r}");
}

#[test]
fn two_boats_heading_for_one_cell_pay_5_each() {
    let map = corridor([0.2, 0.5, 0.9, 0.4, 0.3]);
    let r = objective(&map, &[boat(1, 2), boat(1, 4)], 0.0, &[&[Move::E, Move::W]]);
    assert_eq!(r, -10.0);
}

#[test]
fn a_boat_whose_battery_ends_earns_nothing_after() {
    let map = corridor([0.2, 0.5, 0.9, 0.4, 0.3]);
    let mut b = boat(1, 1);
    b.battery = Some(1);
    let r = objective(&map, &[b], 0.0, &[&[Move::E], &[Move::E]]);
    assert!((r - 0.5).abs() < 1e-6, "{r}");
}

fn plan(
    planner: &mut Planner,
    map: &Map,
    visits: &VisitState,
    boats: &[Boat],
    steps_left: u32,
    mask: Option<FirstStepMask<'_>>,
    out_of_time: bool,
) -> (Vec<Move>, onboard::no_heap::planner::PlanReport) {
    plan_offered(
        planner,
        map,
        visits,
        boats,
        steps_left,
        mask,
        None,
        None,
        out_of_time,
    )
}

#[allow(clippy::too_many_arguments)]
fn plan_offered(
    planner: &mut Planner,
    map: &Map,
    visits: &VisitState,
    boats: &[Boat],
    steps_left: u32,
    mask: Option<FirstStepMask<'_>>,
    first: Option<&[Move]>,
    carried: Option<&Plan>,
    out_of_time: bool,
) -> (Vec<Move>, onboard::no_heap::planner::PlanReport) {
    let start = Start {
        map,
        visits,
        t: 0,
        boats,
        failure_probability: planner.config().failure_probability,
    };
    let mut out = vec![Move::Stay; boats.len()];
    let request = PlanRequest {
        steps_left,
        mask,
        seed: 42,
        first,
        carried,
    };
    let report = planner.plan(&start, &request, &mut || out_of_time, &mut out);
    (out, report)
}

#[test]
fn the_planner_goes_the_long_way_to_the_best_cell() {
    // From the middle, two steps left: greedy takes 0.3 then 0.3 (0.6);
    // west is 0.1 then 1.0 (1.1).
    let map = corridor([1.0, 0.1, 0.0, 0.3, 0.3]);
    let visits = VisitState::new(30);
    let boats = [boat(1, 3)];
    let mut greedy = [Move::Stay];
    greedy_moves(&map, &visits, 0, &marks(&boats)[..1], &mut greedy);
    assert_eq!(greedy, [Move::E]);
    let mut planner = Planner::new(PlannerConfig {
        iterations: 200,
        horizon: 30,
        discount: 1.0,
        failure_probability: 0.0,
    });
    let (moves, report) = plan(&mut planner, &map, &visits, &boats, 2, None, false);
    assert_eq!(moves, [Move::W]);
    assert!((report.warm_start - 0.6).abs() < 1e-6, "{report:?}");
    assert!((report.objective - 1.1).abs() < 1e-6, "{report:?}");
    assert_eq!(report.horizon, 2);
}

/// The corridor from its middle, two steps left, and a planner that does
/// no search at all: greedy's E then E scores 0.6, W then W (0.1 + 1.0)
/// 1.1, and a mask that keeps the boat out of the cell to its west.
fn warm_start_scene() -> (Map, VisitState, [Boat; 1], Planner, [bool; MAX_CELLS]) {
    let map = corridor([1.0, 0.1, 0.0, 0.3, 0.3]);
    let planner = Planner::new(PlannerConfig {
        iterations: 0,
        horizon: 30,
        discount: 1.0,
        failure_probability: 0.0,
    });
    let mut west = [false; MAX_CELLS];
    west[map.index(Cell::new(1, 2)).unwrap()] = true;
    (map, VisitState::new(30), [boat(1, 3)], planner, west)
}

#[test]
fn an_offered_first_move_that_scores_better_is_the_warm_start() {
    // The offered W, then greedy's W to the west end.
    let (map, visits, boats, mut planner, west) = warm_start_scene();
    let mut offer = |first: Move, mask: Option<FirstStepMask<'_>>| {
        plan_offered(
            &mut planner,
            &map,
            &visits,
            &boats,
            2,
            mask,
            Some(&[first]),
            None,
            false,
        )
    };
    let (moves, r) = offer(Move::W, None);
    assert_eq!(moves, [Move::W]);
    assert_eq!(r.warm, WarmStart::Offered);
    assert!((r.warm_start - 1.1).abs() < 1e-6, "{r:?}");
    // Offered a worse move (stay: 0 then 0.3), greedy's stays the warm start.
    let (moves, r) = offer(Move::Stay, None);
    assert_eq!(moves, [Move::E]);
    assert_eq!(r.warm, WarmStart::Greedy);
    assert!((r.warm_start - 0.6).abs() < 1e-6, "{r:?}");
    // The careful rule's mask forbids the offered move: not taken.
    let mask = FirstStepMask {
        boat: 0,
        cells: &west,
    };
    let (moves, r) = offer(Move::W, Some(mask));
    assert_eq!(moves, [Move::E]);
    assert_eq!(r.warm, WarmStart::Greedy);
}

#[test]
fn a_carried_plan_that_scores_better_is_the_warm_start() {
    // The carried W, W; the carried W alone, greedy's W after it, the
    // same.
    let (map, visits, boats, mut planner, west) = warm_start_scene();
    let mut carry = |steps: &[&[Move]], mask: Option<FirstStepMask<'_>>| {
        let carried = plan_of(steps);
        plan_offered(
            &mut planner,
            &map,
            &visits,
            &boats,
            2,
            mask,
            None,
            Some(&carried),
            false,
        )
    };
    for steps in [&[&[Move::W][..], &[Move::W]][..], &[&[Move::W]]] {
        let (moves, r) = carry(steps, None);
        assert_eq!(moves, [Move::W], "{steps:?}");
        assert_eq!(r.warm, WarmStart::Carried, "{steps:?}");
        assert!((r.warm_start - 1.1).abs() < 1e-6, "{r:?}");
    }
    // A carried plan worse than greedy's (stay, stay: 0) is not taken.
    let (moves, r) = carry(&[&[Move::Stay], &[Move::Stay]], None);
    assert_eq!(moves, [Move::E]);
    assert_eq!(r.warm, WarmStart::Greedy);
    // Nor one whose first move the careful rule forbids.
    let mask = FirstStepMask {
        boat: 0,
        cells: &west,
    };
    let (moves, r) = carry(&[&[Move::W], &[Move::W]], Some(mask));
    assert_eq!(moves, [Move::E]);
    assert_eq!(r.warm, WarmStart::Greedy);
}

#[test]
fn the_plan_carried_on_is_the_chosen_plan_one_step_on() {
    // Two steps left from the middle of the corridor: the best plan is
    // W, W (0.1 + 1.0); one step on, what is carried is its second move.
    let map = corridor([1.0, 0.1, 0.0, 0.3, 0.3]);
    let visits = VisitState::new(30);
    let boats = [boat(1, 3)];
    let mut planner = Planner::new(PlannerConfig {
        iterations: 300,
        horizon: 30,
        discount: 1.0,
        failure_probability: 0.0,
    });
    assert_eq!(planner.carried().len, 0, "nothing planned yet");
    let (moves, r) = plan(&mut planner, &map, &visits, &boats, 2, None, false);
    assert_eq!(moves, [Move::W]);
    assert!((r.objective - 1.1).abs() < 1e-6, "{r:?}");
    let carried = planner.carried();
    assert_eq!(carried.len, 1);
    assert_eq!(carried.moves[0][0], Move::W);
    // Played from where the fleet now is, it is worth what is left: 1.0.
    let moved = [boat(1, 2)];
    let start = Start {
        map: &map,
        visits: &visits,
        t: 1,
        boats: &moved,
        failure_probability: 0.0,
    };
    let mut rest = carried;
    let mut scratch = VisitState::new(30);
    assert!((play(&start, &mut rest, Tail::None, &mut scratch) - 1.0).abs() < 1e-6);
}

#[test]
fn each_first_move_is_worth_the_best_plan_that_starts_with_it() {
    // Two steps left from the middle of the corridor (importances 1.0,
    // 0.1, here 0.0, 0.3, 0.3), no failures: W then W is the plan (1.1);
    // E is worth E then E (0.6; E then W back is 0.3); each of the six
    // moves onto land is −5 where the boat stays, then E (0.3): −4.7.
    let map = corridor([1.0, 0.1, 0.0, 0.3, 0.3]);
    let visits = VisitState::new(30);
    let mut planner = Planner::new(PlannerConfig {
        iterations: 300,
        horizon: 30,
        discount: 1.0,
        failure_probability: 0.0,
    });
    let start = |boats| Start {
        map: &map,
        visits: &visits,
        t: 0,
        boats,
        failure_probability: 0.0,
    };
    let mut values = [[0.0f32; 8]; 2];
    let alone = [boat(1, 3)];
    planner.first_move_values(&start(&alone), &mut values[..1]);
    assert!(values[0].iter().all(|v| v.is_nan()), "nothing planned yet");
    let (moves, _) = plan(&mut planner, &map, &visits, &alone, 2, None, false);
    assert_eq!(moves, [Move::W]);
    planner.first_move_values(&start(&alone), &mut values[..1]);
    for (m, v) in Move::ACTIONS.into_iter().zip(values[0]) {
        let expected = match m {
            Move::W => 1.1,
            Move::E => 0.6,
            _ => -4.7,
        };
        assert!(
            (v - expected).abs() < 1e-5,
            "{m:?}: {v}, expected {expected}"
        );
    }
    // A dead boat (at the east end, out of the plan's way) has no moves
    // to value.
    let mut dead = boat(1, 5);
    dead.dead = true;
    let pair = [boat(1, 3), dead];
    plan(&mut planner, &map, &visits, &pair, 2, None, false);
    planner.first_move_values(&start(&pair), &mut values);
    assert!(
        (values[0][Move::ACTIONS.iter().position(|&m| m == Move::W).unwrap()] - 1.1).abs() < 1e-5
    );
    assert!(values[1].iter().all(|v| v.is_nan()), "{:?}", values[1]);
}

#[test]
fn nothing_of_the_last_step_is_carried_into_the_next_plan() {
    // A planner that planned step 0 plans step 1 as a fresh planner does:
    // only the view, the seed and the step go in (a plan carried over
    // would let boats with equal views plan apart).
    let (map, visits, boats) = fleet_scene();
    let config = PlannerConfig {
        iterations: 400,
        ..PlannerConfig::default()
    };
    let at = |planner: &mut Planner, t: u32, boats: &[Boat]| {
        let start = Start {
            map: &map,
            visits: &visits,
            t,
            boats,
            failure_probability: 0.05,
        };
        let request = PlanRequest {
            steps_left: 30 - t,
            mask: None,
            seed: 42,
            first: None,
            carried: None,
        };
        let mut out = vec![Move::Stay; boats.len()];
        let report = planner.plan(&start, &request, &mut || false, &mut out);
        (out, report)
    };
    let mut used = Planner::new(config);
    let (first, _) = at(&mut used, 0, &boats);
    let mut moved = boats;
    for (b, &m) in moved.iter_mut().zip(&first) {
        b.cell = map.target(b.cell, m).unwrap_or(b.cell);
    }
    assert_eq!(
        at(&mut used, 1, &moved),
        at(&mut Planner::new(config), 1, &moved)
    );
}

/// Four boats on the 14×10 lake, part of it visited.
fn fleet_scene() -> (Box<Map>, VisitState, [Boat; 4]) {
    let map = common::map14();
    let mut visits = VisitState::new(30);
    for (k, i) in map.water_indices().step_by(3).enumerate() {
        visits.visit(i, (k % 5) as u32);
    }
    let d = map.deploy_cells();
    let boats = [
        boat(d[0].row, d[0].col),
        boat(d[1].row, d[1].col),
        boat(d[2].row, d[2].col),
        Boat {
            battery: Some(4),
            ..boat(d[3].row, d[3].col)
        },
    ];
    (map, visits, boats)
}

#[test]
fn the_same_view_and_seed_give_the_same_plan_on_every_boat() {
    let (map, visits, boats) = fleet_scene();
    let config = PlannerConfig {
        iterations: 500,
        ..PlannerConfig::default()
    };
    // Two boats, each with its own planner.
    let [a, b] = [0, 1].map(|_| {
        plan(
            &mut Planner::new(config),
            &map,
            &visits,
            &boats,
            30,
            None,
            false,
        )
    });
    assert_eq!(a, b);
    assert_eq!(a.1.iterations, 500);
}

#[test]
fn the_plan_is_never_worse_than_its_warm_start() {
    let (map, visits, boats) = fleet_scene();
    for iterations in [0, 1, 10, 300] {
        let mut planner = Planner::new(PlannerConfig {
            iterations,
            ..PlannerConfig::default()
        });
        for steps_left in [1, 5, 30] {
            let (_, r) = plan(&mut planner, &map, &visits, &boats, steps_left, None, false);
            assert!(r.objective >= r.warm_start, "{r:?}");
        }
    }
}

#[test]
fn out_of_time_the_warm_start_decides_and_says_so() {
    let (map, visits, boats) = fleet_scene();
    let mut planner = Planner::new(PlannerConfig::default());
    let (moves, report) = plan(&mut planner, &map, &visits, &boats, 30, None, true);
    assert!(report.timed_out);
    assert_eq!(report.iterations, 0);
    assert_eq!(report.objective, report.warm_start);
    let mut greedy = [Move::Stay; 4];
    greedy_moves(&map, &visits, 0, &marks(&boats)[..4], &mut greedy);
    assert_eq!(moves, greedy);
}

#[test]
fn a_masked_boat_never_moves_into_an_avoided_cell() {
    let (map, visits, boats) = fleet_scene();
    // Avoid every water cell but the boat's own: it can only stay.
    let mut cells = [true; MAX_CELLS];
    cells[map.index(boats[1].cell).unwrap()] = false;
    let mask = FirstStepMask {
        boat: 1,
        cells: &cells,
    };
    let mut planner = Planner::new(PlannerConfig {
        iterations: 400,
        ..PlannerConfig::default()
    });
    let (moves, _) = plan(&mut planner, &map, &visits, &boats, 30, Some(mask), false);
    assert_eq!(moves[1], Move::Stay);
    assert!(moves.len() <= MAX_BOATS);
}

#[test]
fn a_planner_fits_in_16_kib_with_its_plans_and_scratch() {
    // No heap: everything the search touches is inside the value.
    let size = core::mem::size_of::<Planner>();
    assert!(size <= 16 * 1024, "{size} bytes");
}
