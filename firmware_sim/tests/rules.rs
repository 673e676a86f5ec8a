//! The ground truth, one test per rule of the environment.

mod common;

use std::sync::Arc;

use firmware_sim::batch::{BatchEnv, BatchView};
use firmware_sim::env::{Charges, ConfigError, Deploy, Env, EnvConfig, episode_seed};
use onboard::no_heap::world::Map;
use onboard::no_heap::world::observation::View;
use onboard::no_heap::world::step::CollisionKind;
use protocol::{Cell, Move};

/// A 7×7 grid: land border, 5×5 water inside with importance 0.1·(row+col)/…
/// and one land cell at (3,3).
fn open_map() -> Arc<Map> {
    let mut mask = String::new();
    let mut imp = String::new();
    for r in 0..7 {
        let mut mrow = Vec::new();
        let mut irow = Vec::new();
        for c in 0..7 {
            let water = (1..6).contains(&r) && (1..6).contains(&c) && (r, c) != (3, 3);
            mrow.push(if water { "1" } else { "0" }.to_string());
            irow.push(if water {
                format!("{}", 0.5 + 0.05 * (r + c) as f32)
            } else {
                "0".into()
            });
        }
        mask.push_str(&(mrow.join(",") + "\n"));
        imp.push_str(&(irow.join(",") + "\n"));
    }
    let deploy = [
        Cell::new(1, 1),
        Cell::new(1, 5),
        Cell::new(5, 1),
        Cell::new(5, 5),
    ];
    Arc::new(Map::from_csv(&mask, &imp, &deploy, 100.0).unwrap())
}

fn fixed(map: &Arc<Map>, cells: &[(u8, u8)]) -> Env {
    fixed_with(map, cells, |_| {})
}

fn fixed_with(map: &Arc<Map>, cells: &[(u8, u8)], tweak: impl FnOnce(&mut EnvConfig)) -> Env {
    let mut cfg = EnvConfig::paper(cells.len());
    cfg.deploy = Deploy::Fixed(cells.iter().map(|&(r, c)| Cell::new(r, c)).collect());
    cfg.failure_probability = 0.0;
    tweak(&mut cfg);
    Env::new(map.clone(), cfg, 7).unwrap()
}

fn importance(map: &Map, r: u8, c: u8) -> f32 {
    map.importance_index(map.index(Cell::new(r, c)).unwrap())
}

#[test]
fn a_move_onto_land_is_illegal_the_boat_stays_and_pays_5() {
    let map = open_map();
    let mut env = fixed(&map, &[(1, 1)]);
    let out = env.step(&[Move::N]).unwrap();
    assert!(out.events[0].illegal);
    assert_eq!(out.rewards[0], -5.0);
    assert_eq!(env.boats()[0].cell, Cell::new(1, 1));
    // The land cell inside the lake too.
    let mut env = fixed(&map, &[(2, 2)]);
    let out = env.step(&[Move::SE]).unwrap();
    assert!(out.events[0].illegal && out.rewards[0] == -5.0);
}

#[test]
fn two_boats_with_the_same_target_both_stay_and_pay_5() {
    let map = open_map();
    let mut env = fixed(&map, &[(1, 1), (1, 3)]);
    let out = env.step(&[Move::E, Move::W]).unwrap();
    for i in 0..2 {
        assert_eq!(out.events[i].collision, Some(CollisionKind::SameTarget));
        assert_eq!(out.rewards[i], -5.0);
    }
    assert_eq!(env.boats()[0].cell, Cell::new(1, 1));
    assert_eq!(env.boats()[1].cell, Cell::new(1, 3));
}

#[test]
fn two_boats_swapping_cells_both_stay_and_pay_5() {
    let map = open_map();
    let mut env = fixed(&map, &[(1, 1), (1, 2)]);
    let out = env.step(&[Move::E, Move::W]).unwrap();
    for i in 0..2 {
        assert_eq!(out.events[i].collision, Some(CollisionKind::Swap));
        assert_eq!(out.rewards[i], -5.0);
    }
    // Diagonal swap too.
    let mut env = fixed(&map, &[(1, 1), (2, 2)]);
    let out = env.step(&[Move::SE, Move::NW]).unwrap();
    assert_eq!(out.events[0].collision, Some(CollisionKind::Swap));
}

#[test]
fn following_a_boat_that_leaves_is_allowed() {
    let map = open_map();
    let mut env = fixed(&map, &[(1, 1), (1, 2)]);
    let out = env.step(&[Move::E, Move::E]).unwrap();
    assert!(out.events[..2].iter().all(|e| e.collision.is_none()));
    assert_eq!(env.boats()[0].cell, Cell::new(1, 2));
    assert_eq!(env.boats()[1].cell, Cell::new(1, 3));
}

#[test]
fn moving_into_a_boat_that_stays_collides_in_chains() {
    let map = open_map();
    // Boat 0 at (1,3) moves N onto land (illegal, stays); boat 1 follows it
    // into (1,3) and collides; boat 2 follows boat 1 into (1,2), which boat
    // 1 no longer leaves: it collides too. Only the movers pay.
    let mut env = fixed(&map, &[(1, 3), (1, 2), (1, 1)]);
    let out = env.step(&[Move::N, Move::E, Move::E]).unwrap();
    assert!(out.events[0].illegal && out.events[0].collision.is_none());
    assert_eq!(out.events[1].collision, Some(CollisionKind::IntoStayer));
    assert_eq!(out.events[2].collision, Some(CollisionKind::IntoStayer));
    assert_eq!(&out.rewards[..3], &[-5.0, -5.0, -5.0]);
    let cells: Vec<Cell> = env.boats().iter().map(|b| b.cell).collect();
    assert_eq!(
        cells,
        vec![Cell::new(1, 3), Cell::new(1, 2), Cell::new(1, 1)]
    );
    // A boat commanded to stay is a stayer too, and earns 0 itself.
    let mut env = fixed(&map, &[(2, 2), (2, 1)]);
    let out = env.step(&[Move::Stay, Move::E]).unwrap();
    assert_eq!(out.rewards[0], 0.0);
    assert_eq!(out.events[1].collision, Some(CollisionKind::IntoStayer));
}

#[test]
fn a_collision_unblocks_nothing_a_same_target_pair_blocks_a_follower() {
    let map = open_map();
    // Boats 0 and 1 both aim at (2,2) and stop; boat 2 aimed at boat 0's
    // cell (1,1) expecting it to leave: it collides in the second round.
    let mut env = fixed(&map, &[(1, 1), (3, 2), (1, 2)]);
    let out = env.step(&[Move::SE, Move::N, Move::W]).unwrap();
    assert_eq!(out.events[0].collision, Some(CollisionKind::SameTarget));
    assert_eq!(out.events[1].collision, Some(CollisionKind::SameTarget));
    assert_eq!(out.events[2].collision, Some(CollisionKind::IntoStayer));
}

#[test]
fn failures_happen_5_percent_of_the_time_uniformly_over_8_moves() {
    let map = common::load_map("ypacarai_58x38");
    let centre = Cell::new(30, 20);
    assert!(
        Move::ACTIONS
            .iter()
            .all(|&m| map.target(centre, m).is_some())
    );
    // p = 0.05: the rate of drawn failures.
    let mut env = Env::new(
        map.clone(),
        EnvConfig {
            deploy: Deploy::Fixed(vec![centre]),
            mission_steps: 1,
            ..EnvConfig::paper(1)
        },
        1,
    )
    .unwrap();
    let trials = 200_000u64;
    let mut failures = 0u64;
    for k in 0..trials {
        env.reset(episode_seed(11, k));
        failures += u64::from(env.step(&[Move::N]).unwrap().events[0].failed);
    }
    let rate = failures as f64 / trials as f64;
    // 200 000 Bernoulli(0.05) trials: σ ≈ 0.00049; 0.0035 is 7 σ.
    assert!((rate - 0.05).abs() < 0.0035, "failure rate {rate}");
    // p = 1: every executed move is a uniform draw over the 8 moves.
    env = Env::new(
        map,
        EnvConfig {
            deploy: Deploy::Fixed(vec![centre]),
            mission_steps: 1,
            failure_probability: 1.0,
            ..EnvConfig::paper(1)
        },
        1,
    )
    .unwrap();
    let mut counts = [0u64; 8];
    let draws = 80_000u64;
    for k in 0..draws {
        env.reset(episode_seed(12, k));
        let out = env.step(&[Move::N]).unwrap();
        counts[usize::from(out.travelled[0].code())] += 1;
    }
    // Chi-square with 7 degrees of freedom: 24.3 is the 0.1 % quantile.
    let expected = draws as f64 / 8.0;
    let chi2: f64 = counts
        .iter()
        .map(|&c| (c as f64 - expected).powi(2) / expected)
        .sum();
    assert!(
        chi2 < 24.3,
        "moves after failure not uniform: {counts:?} (chi² {chi2:.1})"
    );
}

#[test]
fn importance_is_exhausted_after_5_visits() {
    let map = open_map();
    let mut env = fixed(&map, &[(1, 1)]);
    let target = map.index(Cell::new(1, 2)).unwrap();
    // Go E/W: (1,2) is entered on steps 0, 2, 4, 6, 8, 10.
    let mut entries = Vec::new();
    for k in 0..12 {
        let m = if k % 2 == 0 { Move::E } else { Move::W };
        let out = env.step(&[m]).unwrap();
        if m == Move::E {
            entries.push(out.rewards[0]);
        }
    }
    assert_eq!(env.visits().visits(target), 6);
    assert_eq!(env.visits().importance(&map, target), 0.0);
    let i = importance(&map, 1, 2);
    // First entry: unvisited, pays I. Later entries: the cell was sampled at
    // the end of the step before last, so W = 1 of 30 at the start of the
    // entering step, and importance is I·(1 − 0.2k); the 6th pays exactly 0.
    assert!((entries[0] - i).abs() < 1e-6);
    for (k, r) in entries.iter().enumerate().skip(1) {
        let want = i * (1.0 - 0.2 * k as f32).max(0.0) / 30.0;
        assert!((r - want).abs() < 1e-6, "entry {k}: {r} vs {want}");
    }
    assert_eq!(entries[5], 0.0);
}

#[test]
fn idleness_resets_where_boats_are_grows_and_starts_at_max() {
    let map = open_map();
    let mut env = fixed(&map, &[(1, 1)]);
    let start = map.index(Cell::new(1, 1)).unwrap();
    let far = map.index(Cell::new(5, 5)).unwrap();
    assert_eq!(
        env.visits().idleness(start, env.t()),
        0,
        "deploy cell sampled at t=0"
    );
    assert_eq!(env.visits().idleness(far, env.t()), 30);
    env.step(&[Move::E]).unwrap();
    env.step(&[Move::E]).unwrap();
    env.step(&[Move::S]).unwrap();
    assert_eq!(env.visits().idleness(start, env.t()), 3);
    assert_eq!(
        env.visits()
            .idleness(map.index(Cell::new(2, 3)).unwrap(), env.t()),
        0
    );
    assert_eq!(env.visits().idleness(far, env.t()), 30, "clipped at max W");
}

#[test]
fn a_diagonal_move_costs_a_tenth() {
    let map = open_map();
    let mut env = fixed(&map, &[(1, 1), (5, 5)]);
    let out = env.step(&[Move::SE, Move::N]).unwrap();
    assert!((out.rewards[0] - (importance(&map, 2, 2) - 0.1)).abs() < 1e-6);
    assert!((out.rewards[1] - importance(&map, 4, 5)).abs() < 1e-6);
}

#[test]
fn a_dead_boat_earns_nothing_stays_and_blocks_its_cell() {
    let map = open_map();
    let mut env = fixed_with(&map, &[(2, 2), (2, 4)], |cfg| {
        cfg.batteries = true;
        cfg.charges = Charges::Fixed(vec![1.0, 0.1]); // boat 1: 3 moves
    });
    for _ in 0..3 {
        env.step(&[Move::E, Move::S]).unwrap();
        env.step(&[Move::W, Move::N]).unwrap();
    }
    // Boat 1 died after its third move, at (3,4).
    let dead = env.boats()[1];
    assert!(dead.dead);
    assert_eq!(dead.cell, Cell::new(3, 4));
    // Boat 0 at (2,2) after 6 steps; walk it into the dead boat.
    assert_eq!(env.boats()[0].cell, Cell::new(2, 2));
    env.step(&[Move::SE, Move::W]).unwrap(); // (3,3) is land: illegal
    env.step(&[Move::E, Move::W]).unwrap(); // → (2,3)
    let out = env.step(&[Move::SE, Move::N]).unwrap(); // into the dead boat
    assert_eq!(out.events[0].collision, Some(CollisionKind::IntoStayer));
    assert_eq!(out.rewards[1], 0.0);
    assert_eq!(
        env.boats()[1].cell,
        Cell::new(3, 4),
        "a dead boat never moves"
    );
    let still_dead = env.visits().last_visit(map.index(Cell::new(3, 4)).unwrap());
    assert_eq!(still_dead, Some(3), "a dead boat samples nothing");
}

#[test]
fn batteries_last_their_charge_in_moves() {
    let map = open_map();
    let mut env = fixed_with(&map, &[(1, 1), (1, 5), (5, 1)], |cfg| {
        cfg.batteries = true;
        cfg.mission_steps = 40;
        cfg.charges = Charges::Fixed(vec![1.0, 0.85, 0.7]);
    });
    let mut died_at = [None; 3];
    for step in 1..=40u32 {
        // Stay put: batteries drain per step all the same.
        let out = env.step(&[Move::Stay, Move::Stay, Move::Stay]).unwrap();
        for (slot, events) in died_at.iter_mut().zip(&out.events) {
            if events.died {
                *slot = Some(step);
            }
        }
    }
    assert_eq!(died_at, [Some(30), Some(25), Some(21)]);
}

#[test]
fn spread_charges_are_a_permutation_of_100_85_70() {
    let map = open_map();
    let mut cfg = EnvConfig::paper(3);
    cfg.batteries = true;
    let mut seen = std::collections::HashSet::new();
    for k in 0..50 {
        let env = Env::new(map.clone(), cfg.clone(), k).unwrap();
        let mut b: Vec<u32> = env.boats().iter().map(|b| b.battery.unwrap()).collect();
        seen.insert(b.clone());
        b.sort();
        assert_eq!(b, vec![21, 25, 30]);
        let cells: std::collections::HashSet<Cell> = env.boats().iter().map(|b| b.cell).collect();
        assert_eq!(cells.len(), 3, "distinct deploy cells");
        assert!(cells.iter().all(|c| map.deploy_cells().contains(c)));
    }
    assert!(seen.len() > 1, "the order is drawn");
}

#[test]
fn the_same_seed_gives_the_same_episode_bit_for_bit() {
    let map: Arc<Map> = common::map14();
    let run = |seed: u64| {
        let mut cfg = EnvConfig::paper(4);
        cfg.batteries = true;
        let mut env = Env::new(map.clone(), cfg, seed).unwrap();
        let mut log = Vec::new();
        let mut obs = vec![0.0f32; env.observation_len()];
        let mut k = 0usize;
        while !env.done() {
            let moves: Vec<Move> = (0..4).map(|i| Move::ACTIONS[(k * 3 + i * 5) % 8]).collect();
            let out = env.step(&moves).unwrap();
            env.observe(View::Shared, &mut obs);
            log.push((
                out.rewards.map(f32::to_bits),
                env.boats().to_vec(),
                obs.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            ));
            k += 1;
        }
        log
    };
    assert_eq!(run(42), run(42));
    assert_ne!(run(42), run(43));
}

#[test]
fn bad_configurations_are_refused_with_a_reason() {
    let map = open_map();
    let e = Env::new(map.clone(), EnvConfig::paper(5), 0).unwrap_err();
    assert!(matches!(
        e,
        ConfigError::Agents {
            agents: 5,
            deploy_cells: 4
        }
    ));
    let e = Env::new(
        map.clone(),
        EnvConfig {
            failure_probability: 1.5,
            ..EnvConfig::paper(1)
        },
        0,
    )
    .unwrap_err();
    assert!(e.to_string().contains("1.5"));
    let mut env = fixed(&map, &[(1, 1)]);
    assert!(matches!(
        env.step(&[]),
        Err(ConfigError::ActionCount {
            expected: 1,
            got: 0
        })
    ));
    let e = Env::new(
        map.clone(),
        EnvConfig {
            deploy: Deploy::Fixed(vec![Cell::new(3, 3)]),
            ..EnvConfig::paper(1)
        },
        0,
    )
    .unwrap_err();
    assert!(e.to_string().contains("not a water cell"));
    let mut env = fixed_with(&map, &[(1, 1)], |c| c.mission_steps = 1);
    env.step(&[Move::E]).unwrap();
    assert_eq!(env.step(&[Move::W]).unwrap_err(), ConfigError::MissionOver);
}

#[test]
fn the_batch_writes_each_envs_observation_and_resets_finished_ones() {
    let map: Arc<Map> = common::map14();
    let cfg = EnvConfig::paper(2);
    for view in [BatchView::Shared, BatchView::PerBoat] {
        let mut batch = BatchEnv::new(map.clone(), cfg.clone(), 3, 5, view).unwrap();
        let stride = batch.observation_stride();
        let mut obs = vec![0.0; stride * 3];
        let mut rewards = vec![0.0; 6];
        let mut dones = vec![false; 3];
        let actions: Vec<i64> = vec![2, 4, 6, 0, 1, 3];
        let mut ended = 0;
        for step in 0..30 {
            let finished = batch
                .step(&actions, &mut rewards, &mut dones, &mut obs)
                .unwrap();
            ended += finished.len();
            assert_eq!(dones.iter().all(|&d| d), step == 29);
            for (k, env) in batch.envs().iter().enumerate() {
                let one = env.observation_len();
                let mut want = vec![0.0; one];
                let views = if view == BatchView::Shared {
                    vec![View::Shared]
                } else {
                    vec![View::Ego(0), View::Ego(1)]
                };
                for (v, chunk) in views
                    .into_iter()
                    .zip(obs[k * stride..(k + 1) * stride].chunks(one))
                {
                    env.observe(v, &mut want);
                    assert_eq!(chunk, &want[..]);
                }
            }
        }
        assert_eq!(ended, 3);
        assert!(
            batch.envs().iter().all(|e| e.t() == 0),
            "finished envs restarted"
        );
        assert!(
            batch
                .step(&[9, 0, 0, 0, 0, 0], &mut rewards, &mut dones, &mut obs)
                .is_err()
        );
        assert!(
            batch
                .step(&actions[..5], &mut rewards, &mut dones, &mut obs)
                .is_err()
        );
    }
}

#[test]
fn batch_decide_applies_the_core_conflict_rule_to_each_env() {
    let map: Arc<Map> = common::map14();
    let batch = BatchEnv::new(map.clone(), EnvConfig::paper(3), 4, 9, BatchView::Shared).unwrap();
    // Scores that make every boat want the same direction (a conflict-prone
    // choice), different per environment.
    let mut scores = vec![0.0f32; 4 * 3 * 8];
    for k in 0..4 {
        for i in 0..3 {
            for a in 0..8 {
                scores[(k * 3 + i) * 8 + a] = ((a + k) % 8) as f32;
            }
        }
    }
    let mut codes = vec![0i64; 12];
    batch.decide(&scores, &mut codes).unwrap();
    for (k, env) in batch.envs().iter().enumerate() {
        let rows: Vec<[f32; 8]> = (0..3)
            .map(|i| {
                scores[(k * 3 + i) * 8..(k * 3 + i + 1) * 8]
                    .try_into()
                    .unwrap()
            })
            .collect();
        let mut want = [Move::Stay; 3];
        onboard::no_heap::baseline::deconflict(&map, &env.marks()[..3], &rows, &mut want);
        let got: Vec<Move> = codes[k * 3..(k + 1) * 3]
            .iter()
            .map(|&c| Move::from_code(c as u8).unwrap())
            .collect();
        assert_eq!(got, want.to_vec());
        // No two boats aim at the same cell.
        let targets: std::collections::HashSet<Cell> = (0..3)
            .map(|i| env.boats()[i].cell.moved(got[i]).unwrap())
            .collect();
        assert_eq!(targets.len(), 3);
    }
    assert!(batch.decide(&scores[..5], &mut codes).is_err());
}

/// The batch's field planes hold idleness and importance apart, as the
/// rules set them: worked by hand for one boat going east twice from
/// (1,1) on the open map, and on every water cell the image's gray is
/// 1 − W·I of the two planes.
#[test]
fn the_batch_fields_are_idleness_and_importance_apart() {
    let map = open_map();
    let mut cfg = EnvConfig::paper(1);
    cfg.deploy = Deploy::Fixed(vec![Cell::new(1, 1)]);
    cfg.failure_probability = 0.0;
    let mut batch = BatchEnv::new(map.clone(), cfg, 1, 3, BatchView::Shared).unwrap();
    let cells = map.len();
    assert_eq!(batch.field_stride(), 2 * cells);
    let mut obs = vec![0.0; batch.observation_stride()];
    let (mut rewards, mut dones) = (vec![0.0; 1], vec![false; 1]);
    for _ in 0..2 {
        batch
            .step(&[2], &mut rewards, &mut dones, &mut obs)
            .unwrap();
    }
    let mut fields = vec![f32::NAN; 2 * cells];
    batch.fields(&mut fields).unwrap();
    let at = |r: u8, c: u8| map.index(Cell::new(r, c)).unwrap();
    let field = |r: u8, c: u8| (fields[at(r, c)], fields[cells + at(r, c)]);
    // Each cell the boat sampled (at t = 0, 1, 2) lost a fifth of its
    // importance and has waited since; (5,5) was never sampled.
    for (c, waited) in [(1u8, 2.0f32), (2, 1.0), (3, 0.0)] {
        let (w, i) = field(1, c);
        assert!((w - waited / 30.0).abs() < 1e-6, "(1,{c}) idleness {w}");
        assert!(
            (i - 0.8 * importance(&map, 1, c)).abs() < 1e-6,
            "(1,{c}) importance {i}"
        );
    }
    let (w, i) = field(5, 5);
    assert_eq!(w, 1.0);
    assert!((i - importance(&map, 5, 5)).abs() < 1e-6);
    assert_eq!(field(3, 3), (0.0, 0.0), "land");
    assert_eq!(field(0, 0), (0.0, 0.0), "land");
    // The image's gray (every plane) is the product, except under the boat.
    for k in (0..cells).filter(|&k| map.is_water_index(k) && k != at(1, 3)) {
        let gray = 1.0 - fields[k] * fields[cells + k];
        assert!(
            (obs[k] - gray).abs() < 1e-6,
            "cell {k}: gray {} vs {gray}",
            obs[k]
        );
    }
    assert!(
        batch.fields(&mut fields[1..]).is_err(),
        "a short buffer is refused"
    );
}

/// The environment keeps its image step by step, repainting only the cells
/// whose colour changed; at every step of every episode it is the image
/// the core paints from scratch (`write_observation`), bit for bit, for
/// every view, fleet size, battery setting and map size.
#[test]
fn the_kept_image_is_the_image_painted_from_scratch() {
    use onboard::no_heap::world::observation::write_observation;
    let maps = [
        common::map14(),
        Arc::from(
            onboard::boat::map_file::load(&shore::maps::repo_maps_dir().join("ypacarai_58x38"))
                .unwrap()
                .map,
        ),
    ];
    for map in maps {
        for agents in 1..=4usize {
            for batteries in [false, true] {
                let mut cfg = EnvConfig::paper(agents);
                cfg.batteries = batteries;
                let mut env = Env::new(map.clone(), cfg, 7).unwrap();
                let len = env.observation_len();
                let (mut kept, mut fresh) = (vec![0.0f32; len], vec![0.0f32; len]);
                for episode in 0..3u64 {
                    env.reset(episode_seed(agents as u64, episode));
                    let mut k = 0usize;
                    loop {
                        let views = std::iter::once(View::Shared).chain((0..agents).map(View::Ego));
                        for view in views {
                            env.observe(view, &mut kept);
                            let marks = env.marks();
                            write_observation(
                                env.map(),
                                env.visits(),
                                env.t(),
                                &marks[..agents],
                                view,
                                &mut fresh,
                            )
                            .unwrap();
                            let same = kept
                                .iter()
                                .zip(&fresh)
                                .all(|(a, b)| a.to_bits() == b.to_bits());
                            assert!(
                                same,
                                "{agents} boats, batteries {batteries}, t {}, {view:?}",
                                env.t()
                            );
                        }
                        if env.done() {
                            break;
                        }
                        let moves: Vec<Move> = (0..agents)
                            .map(|i| Move::ACTIONS[(k * 7 + i * 3 + episode as usize) % 8])
                            .collect();
                        env.step(&moves).unwrap();
                        k += 1;
                    }
                }
            }
        }
    }
}
