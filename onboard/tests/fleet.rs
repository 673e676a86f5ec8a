//! The FleetView's merge rules, one test per rule: idempotent visits,
//! newest-wins records, gaps filled from move histories, prediction of
//! silent peers, suspect and dead thresholds, care when uncertain.

mod common;

use onboard::no_heap::capacity::MAX_CELLS;
use onboard::no_heap::fleet::{FleetView, PeerStatus, ViewConfig};
use onboard::no_heap::world::{BoatMark, Map, VisitState};
use onboard::protocol::{Cell, HISTORY_LEN, Health, Move, RadioHealth, Report, Trace};

use common::map14;

fn report(step: u8, cell: Cell, history: &[Move]) -> Report {
    let mut h = [Move::Stay; HISTORY_LEN];
    h[..history.len()].copy_from_slice(history);
    Report {
        step,
        cell,
        battery: 90,
        trace: Trace {
            health: Health::Active,
            fallback: false,
            next: Move::Stay,
            history: h,
        },
        radio: RadioHealth::Ok,
    }
}

fn view(map: &Map) -> FleetView {
    let mut v = FleetView::new(0, 3, 30, ViewConfig::default());
    // The launch plan: boats at three deploy cells at step 0.
    for (b, &c) in map.deploy_cells()[..3].iter().enumerate() {
        assert!(v.record_position(map, b, 0, c));
    }
    v
}

/// A move that stays on water for two steps from `c`.
fn two_step_move(map: &Map, c: Cell) -> Move {
    Move::ACTIONS
        .into_iter()
        .find(|&m| map.target(c, m).and_then(|x| map.target(x, m)).is_some())
        .expect("a lake cell has a two-step move")
}

fn visits_of(v: &FleetView, map: &Map, c: Cell) -> (u8, Option<u32>) {
    let i = map.index(c).unwrap();
    (v.visits().visits(i), v.visits().last_visit(i))
}

#[test]
fn hearing_a_report_twice_or_out_of_order_counts_each_visit_once() {
    let map = map14();
    let mut v = view(&map);
    let start = map.deploy_cells()[1];
    let m = two_step_move(&map, start);
    let a = map.target(start, m).unwrap();
    let b = map.target(a, m).unwrap();
    let r2 = report(2, b, &[m, m]);
    let r1 = report(1, a, &[m]);
    // Step 2 first (its history fills step 1), then step 1, then step 2 again.
    let m = v.merge_report(&map, 1, 102, 2, &r2);
    assert_eq!(m.new_visits, 2, "steps 2 and 1 (step 0 was known)");
    let m = v.merge_report(&map, 1, 101, 1, &r1);
    assert_eq!(m.new_visits, 0);
    assert!(
        m.stale,
        "an older sequence number does not replace the record"
    );
    assert_eq!(v.merge_report(&map, 1, 102, 2, &r2).new_visits, 0);
    assert_eq!(visits_of(&v, &map, a), (1, Some(1)));
    assert_eq!(visits_of(&v, &map, b), (1, Some(2)));
    assert_eq!(v.known(1), Some((2, b)));
}

#[test]
fn the_newest_record_wins_by_sequence_number() {
    let map = map14();
    let mut v = view(&map);
    let c = map.deploy_cells()[2];
    let mut newer = report(3, c, &[Move::Stay; 3]);
    newer.battery = 40;
    let mut older = report(2, c, &[Move::Stay; 2]);
    older.battery = 60;
    v.merge_report(&map, 2, 0x0001_0005, 3, &newer);
    v.merge_report(&map, 2, 0x0001_0004, 2, &older);
    assert_eq!(v.record(2).unwrap().battery, 40);
    // A new boot epoch is a higher sequence number: it wins.
    let mut reboot = report(3, c, &[]);
    reboot.battery = 100;
    v.merge_report(&map, 2, 0x0002_0000, 3, &reboot);
    assert_eq!(v.record(2).unwrap().battery, 100);
}

#[test]
fn a_gap_is_filled_from_the_move_history() {
    let map = map14();
    let mut v = view(&map);
    let mut cell = map.deploy_cells()[1];
    let mut path = vec![cell];
    let mut moves = Vec::new();
    for _ in 0..5 {
        let m = two_step_move(&map, cell);
        cell = map.target(cell, m).unwrap();
        moves.push(m);
        path.push(cell);
    }
    // Only step 5 is heard; its history (newest first) gives steps 1..4.
    let history: Vec<Move> = moves.iter().rev().copied().collect();
    let m = v.merge_report(&map, 1, 200, 5, &report(5, cell, &history));
    assert_eq!(m.new_visits, 5);
    for (s, &c) in path.iter().enumerate() {
        assert_eq!(v.track(1, s as u32), Some(c), "step {s}");
    }
}

#[test]
fn a_silent_peer_is_predicted_then_suspect_then_presumed_dead() {
    let map = map14();
    let mut v = view(&map);
    let start = map.deploy_cells()[1];
    let m = two_step_move(&map, start);
    // Boat 1 is silent from step 1 on; the fleet planned `m`, `m` for it.
    for k in 0..2 {
        v.record_plan(k, &[Move::Stay, m, Move::Stay]);
    }
    assert_eq!(v.status(1, 0), PeerStatus::Fresh);
    assert_eq!(v.status(1, 2), PeerStatus::Silent(2));
    let expect = map.target(map.target(start, m).unwrap(), m).unwrap();
    assert_eq!(v.believed_cell(&map, 1, 2), Some(expect));
    assert_eq!(v.status(1, 3), PeerStatus::Suspect(3));
    assert_eq!(v.status(1, 10), PeerStatus::Dead);
    // Predicted visits count for the decision only, never in the view.
    let mut marks = [BoatMark {
        cell: Cell::new(0, 0),
        dead: true,
    }; 8];
    let mut decision = VisitState::new(30);
    v.situation(&map, 2, &mut marks, &mut decision);
    assert_eq!(marks[1].cell, expect);
    let i = map.index(expect).unwrap();
    assert_eq!(decision.visits(i), 1);
    assert_eq!(v.visits().visits(i), 0);
    // Presumed dead: painted dead where it was last confirmed.
    v.situation(&map, 10, &mut marks, &mut decision);
    assert_eq!(
        marks[1],
        BoatMark {
            cell: start,
            dead: true
        }
    );
    // Heard again: fresh.
    v.merge_report(&map, 1, 300, 11, &report(11, start, &[]));
    assert_eq!(v.status(1, 11), PeerStatus::Fresh);
}

#[test]
fn a_farewell_makes_a_boat_dead_and_an_obstacle_from_its_step() {
    let map = map14();
    let mut v = view(&map);
    let c = map.deploy_cells()[2];
    for s in 1..4 {
        v.record_position(&map, 2, s, c);
    }
    v.merge_farewell(&map, 2, 4, c);
    assert_eq!(v.status(2, 4), PeerStatus::Dead);
    // Nothing after its death is merged.
    assert!(!v.record_position(&map, 2, 5, c));
    let mut marks = [BoatMark {
        cell: Cell::new(0, 0),
        dead: false,
    }; 8];
    let mut decision = VisitState::new(30);
    v.situation(&map, 6, &mut marks, &mut decision);
    assert_eq!(
        marks[2],
        BoatMark {
            cell: c,
            dead: true
        }
    );
    // An announced death leaves the view certain (once the others' steps
    // are all known; a gap in a live boat's track would not).
    for b in 0..2 {
        for s in 1..=6 {
            v.record_position(&map, b, s, map.deploy_cells()[b]);
        }
    }
    assert!(!v.uncertain(6));
}

#[test]
fn an_uncertain_view_avoids_where_peers_may_be() {
    let map = map14();
    let mut v = view(&map);
    let mut blocked = [false; MAX_CELLS];
    // Everyone heard at step 0: certain, nothing blocked.
    assert!(!v.uncertain(0));
    assert!(!v.uncertain_cells(&map, 0, &mut blocked));
    // Step 1: boat 0 (me) and boat 2 heard, boat 1 silent.
    v.record_position(&map, 0, 1, map.deploy_cells()[0]);
    v.record_position(&map, 2, 1, map.deploy_cells()[2]);
    assert!(v.uncertain(1));
    assert!(v.uncertain_cells(&map, 1, &mut blocked));
    let near = |c: Cell, r: i32| -> Vec<usize> {
        (0..map.len())
            .filter(|&i| {
                let x = map.cell(i);
                map.is_water_index(i)
                    && (i32::from(x.row) - i32::from(c.row)).abs() <= r
                    && (i32::from(x.col) - i32::from(c.col)).abs() <= r
            })
            .collect()
    };
    // Silent 1 step: within 2 moves of its last cell (its neighbours
    // certainly); heard boat 2: within 1.
    let mut must = near(map.deploy_cells()[1], 1);
    must.extend(near(map.deploy_cells()[2], 1));
    for i in must {
        assert!(blocked[i], "{:?}", map.cell(i));
    }
    // A water cell far from both peers stays allowed.
    let d = |i: usize, c: Cell| {
        let x = map.cell(i);
        (i32::from(x.row) - i32::from(c.row))
            .abs()
            .max((i32::from(x.col) - i32::from(c.col)).abs())
    };
    let far = (0..map.len())
        .find(|&i| {
            map.is_water_index(i)
                && d(i, map.deploy_cells()[1]) > 4
                && d(i, map.deploy_cells()[2]) > 4
        })
        .expect("a far water cell");
    assert!(!blocked[far]);
}

#[test]
fn digests_raise_a_floor_that_never_counts_a_visit_twice() {
    let map = map14();
    // Boat 0 knows boat 1's walk; boat 2's view has only the launch plan.
    let mut knows = view(&map);
    let start = map.deploy_cells()[1];
    let m = two_step_move(&map, start);
    let a = map.target(start, m).unwrap();
    let b = map.target(a, m).unwrap();
    knows.merge_report(&map, 1, 10, 2, &report(2, b, &[m, m]));
    let mut learns = FleetView::new(2, 3, 30, ViewConfig::default());
    for (boat, &c) in map.deploy_cells()[..3].iter().enumerate() {
        learns.record_position(&map, boat, 0, c);
    }
    let mut confirmed = VisitState::new(30);
    let chunks = FleetView::digest_chunks(&map);
    assert_eq!(chunks, map.water_count().div_ceil(16));
    for chunk in 0..chunks {
        let d = knows.digest_chunk(&map, 2, chunk);
        assert!(learns.merge_digest(&map, 2, &d) <= d.cells.len());
        // Twice: nothing more.
        assert_eq!(learns.merge_digest(&map, 2, &d), 0);
    }
    learns.confirmed_visits(&map, &mut confirmed);
    for c in [a, b] {
        let i = map.index(c).unwrap();
        assert_eq!(confirmed.visits(i), 1, "{c:?}");
    }
    assert_eq!(confirmed.last_visit(map.index(b).unwrap()), Some(2));
    // The same visits learned later from a Report's history: still once.
    learns.merge_report(&map, 1, 10, 2, &report(2, b, &[m, m]));
    learns.confirmed_visits(&map, &mut confirmed);
    assert_eq!(confirmed.visits(map.index(a).unwrap()), 1);
    assert_eq!(confirmed.visits(map.index(b).unwrap()), 1);
}
