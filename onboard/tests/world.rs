//! The lake world of the core: map loading and validation, visit rules,
//! the observation image value by value, paths and the baselines.

mod common;

use onboard::boat::map_file;
use onboard::no_heap::baseline::{LawnMower, deconflict, greedy_moves};
use onboard::no_heap::world::map::GridKind;
use onboard::no_heap::world::observation::{
    AGENT_COLOURS, DEAD_COLOUR, LAND_COLOUR, OTHER_BOAT_COLOUR, SHARED_ENCODING, View,
    observation_len, write_observation,
};
use onboard::no_heap::world::path::{distances_to, first_step};
use onboard::no_heap::world::reward::{arrival_reward, mean_weighted_idleness, travel_reward};
use onboard::no_heap::world::visits::DEPLETION_VISITS;
use onboard::no_heap::world::{BoatMark, Map, MapError, VisitState};
use protocol::{Cell, Move};

use common::map14;

/// A 4×5 lake: land border, water inside except (2,2).
const SMALL_MASK: &str = "0,0,0,0,0\n0,1,1,1,0\n0,1,0,1,0\n0,0,0,0,0\n";
const SMALL_IMPORTANCE: &str = "0,0,0,0,0\n0,1,0.5,0.75,0\n0,0.5,0,1,0\n0,0,0,0,0\n";

fn small() -> Map {
    Map::from_csv(
        SMALL_MASK,
        SMALL_IMPORTANCE,
        &[Cell::new(1, 1), Cell::new(1, 3)],
        100.0,
    )
    .expect("small map")
}

mod maps {
    use super::*;

    #[test]
    fn shipped_maps_load_with_the_expected_water() {
        for (name, rows, cols, water) in [
            ("ypacarai_14x10", 14, 10, 56),
            ("ypacarai_29x19", 29, 19, 213),
            ("ypacarai_29x19_alt", 29, 19, 213),
            ("ypacarai_58x38", 58, 38, 827),
        ] {
            let f = map_file::load(&common::maps_dir().join(name)).unwrap();
            assert_eq!(f.name, name);
            assert_eq!(
                (f.map.rows(), f.map.cols(), f.map.water_count()),
                (rows, cols, water)
            );
            assert_eq!(f.map.deploy_cells().len(), 5);
        }
    }

    #[test]
    fn fingerprint_depends_on_grids_only() {
        let a = map14();
        let b = map_file::load(&common::maps_dir().join("ypacarai_14x10"))
            .unwrap()
            .map;
        assert_eq!(a.fingerprint(), b.fingerprint());
        let alt = map_file::load(&common::maps_dir().join("ypacarai_29x19_alt"))
            .unwrap()
            .map;
        let base = map_file::load(&common::maps_dir().join("ypacarai_29x19"))
            .unwrap()
            .map;
        assert_ne!(alt.fingerprint(), base.fingerprint());
        let other_deploy =
            Map::from_csv(SMALL_MASK, SMALL_IMPORTANCE, &[Cell::new(1, 2)], 5.0).unwrap();
        assert_eq!(other_deploy.fingerprint(), small().fingerprint());
    }

    fn rejects(mask: &str, importance: &str, deploy: &[Cell]) -> MapError {
        Map::from_csv(mask, importance, deploy, 100.0).unwrap_err()
    }

    #[test]
    fn ragged_rows_are_refused() {
        let e = rejects("0,0,0\n0,1\n", "0,0,0\n0,1,0\n", &[Cell::new(1, 1)]);
        assert_eq!(
            e,
            MapError::RaggedRow {
                grid: GridKind::Mask,
                row: 1,
                expected: 3,
                found: 2
            }
        );
        assert!(e.to_string().contains("mask grid row 1 has 2 values"));
    }

    #[test]
    fn values_other_than_water_or_land_are_refused() {
        let e = rejects("0,0,0\n0,0.5,0\n", "0,0,0\n0,1,0\n", &[Cell::new(1, 1)]);
        assert_eq!(
            e,
            MapError::MaskValue {
                row: 1,
                col: 1,
                value: 0.5
            }
        );
        let e = rejects("0,0,0\n0,x,0\n", "0,0,0\n0,1,0\n", &[Cell::new(1, 1)]);
        assert_eq!(
            e,
            MapError::NotANumber {
                grid: GridKind::Mask,
                row: 1,
                col: 1
            }
        );
    }

    #[test]
    fn importance_outside_0_1_or_on_land_is_refused() {
        let e = rejects("0,0,0\n0,1,0\n", "0,0,0\n0,1.5,0\n", &[Cell::new(1, 1)]);
        assert_eq!(
            e,
            MapError::ImportanceOutOfRange {
                row: 1,
                col: 1,
                value: 1.5
            }
        );
        let e = rejects("0,0,0\n0,1,0\n", "0,0,0\n0,-0.1,0\n", &[Cell::new(1, 1)]);
        assert!(matches!(e, MapError::ImportanceOutOfRange { .. }));
        let e = rejects("0,0,0\n0,1,0\n", "0,0.3,0\n0,1,0\n", &[Cell::new(1, 1)]);
        assert_eq!(
            e,
            MapError::ImportanceOnLand {
                row: 0,
                col: 1,
                value: 0.3
            }
        );
        assert!(e.to_string().contains("on land"));
    }

    #[test]
    fn no_water_is_refused() {
        assert_eq!(
            rejects("0,0\n0,0\n", "0,0\n0,0\n", &[Cell::new(0, 0)]),
            MapError::NoWater
        );
    }

    #[test]
    fn bad_deploy_cells_are_refused() {
        assert_eq!(
            rejects(SMALL_MASK, SMALL_IMPORTANCE, &[Cell::new(2, 2)]),
            MapError::DeployOnLand(Cell::new(2, 2))
        );
        assert_eq!(
            rejects(
                SMALL_MASK,
                SMALL_IMPORTANCE,
                &[Cell::new(1, 1), Cell::new(1, 1)]
            ),
            MapError::DeployDuplicated(Cell::new(1, 1))
        );
        assert_eq!(
            rejects(SMALL_MASK, SMALL_IMPORTANCE, &[Cell::new(9, 1)]),
            MapError::DeployOutsideGrid(Cell::new(9, 1))
        );
        assert_eq!(
            rejects(SMALL_MASK, SMALL_IMPORTANCE, &[]),
            MapError::NoDeployCells
        );
    }

    #[test]
    fn grids_larger_than_the_capacity_are_refused() {
        let row = vec!["1"; 60].join(",");
        let grid = vec![row; 60].join("\n");
        assert!(matches!(
            rejects(&grid, &grid, &[Cell::new(1, 1)]),
            MapError::TooLarge { .. }
        ));
        let wide = vec!["0"; 300].join(",");
        let e = Map::from_csv(&wide, &wide, &[Cell::new(0, 0)], 1.0).unwrap_err();
        assert!(
            matches!(e, MapError::TooLarge { rows: 1, cols: 300 }),
            "{e:?}"
        );
        // The whole grid is measured, not the part that fitted.
        let square = vec![wide; 300].join("\n");
        let e = Map::from_csv(&square, &square, &[Cell::new(0, 0)], 1.0).unwrap_err();
        assert_eq!(
            e,
            MapError::TooLarge {
                rows: 300,
                cols: 300
            }
        );
        assert!(
            e.to_string().starts_with("map is 300×300 = 90000 cells"),
            "{e}"
        );
    }

    #[test]
    fn a_spreadsheets_byte_order_mark_is_not_a_value() {
        let with_bom = format!("\u{feff}{SMALL_MASK}");
        let plain = Map::from_csv(SMALL_MASK, SMALL_IMPORTANCE, &[Cell::new(1, 1)], 1.0).unwrap();
        let bom = Map::from_csv(&with_bom, SMALL_IMPORTANCE, &[Cell::new(1, 1)], 1.0).unwrap();
        assert_eq!(plain.fingerprint(), bom.fingerprint());
    }

    #[test]
    fn shapes_must_agree_and_cell_size_must_be_positive() {
        let e = rejects("0,0\n0,1\n", "0,0,0\n0,1,0\n", &[Cell::new(1, 1)]);
        assert!(matches!(e, MapError::ShapeMismatch { .. }));
        let e = Map::from_csv(SMALL_MASK, SMALL_IMPORTANCE, &[Cell::new(1, 1)], 0.0).unwrap_err();
        assert_eq!(e, MapError::BadCellSize);
    }

    #[test]
    fn a_broken_map_folder_names_the_file() {
        let dir = std::env::temp_dir().join(format!("lakepatrol-map-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("map.toml"), "name = \"x\"\ncell_size_m = 10.0\n").unwrap();
        let e = map_file::load(&dir).unwrap_err().to_string();
        assert!(e.contains("map.toml") && e.contains("deploy"), "{e}");
        std::fs::write(
            dir.join("map.toml"),
            "name = \"x\"\ncell_size_m = 10.0\ndeploy = [[1, 1]]\n",
        )
        .unwrap();
        let e = map_file::load(&dir).unwrap_err().to_string();
        assert!(e.contains("mask.csv"), "{e}");
        std::fs::write(dir.join("mask.csv"), SMALL_MASK).unwrap();
        std::fs::write(
            dir.join("importance.csv"),
            "0,0,0,0,0\n0,2,0,0,0\n0,0,0,0,0\n0,0,0,0,0\n",
        )
        .unwrap();
        let e = map_file::load(&dir).unwrap_err().to_string();
        assert!(
            e.ends_with("importance.csv: importance 2 at row 1, col 1 is outside [0, 1]"),
            "{e}"
        );
        // A deploy cell with three numbers is refused by key, not cut.
        std::fs::write(
            dir.join("map.toml"),
            "name = \"x\"\ncell_size_m = 10.0\ndeploy = [[1, 1, 4]]\n",
        )
        .unwrap();
        let e = map_file::load(&dir).unwrap_err().to_string();
        assert!(
            e.contains("map.toml: deploy: entry 0: expected [row, col], got 3 numbers (line 3)"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

mod visits {
    use super::*;

    #[test]
    fn idleness_starts_at_max_grows_clips_and_resets_where_visited() {
        let map = small();
        let i = map.index(Cell::new(1, 2)).unwrap();
        let mut v = VisitState::new(30);
        assert_eq!(v.idleness(i, 0), 30);
        assert_eq!(v.idleness(i, 100), 30);
        v.visit(i, 10);
        assert_eq!(v.idleness(i, 10), 0);
        assert_eq!(v.idleness(i, 11), 1);
        assert_eq!(v.idleness(i, 39), 29);
        assert_eq!(v.idleness(i, 40), 30);
        assert_eq!(v.idleness(i, 500), 30, "clipped at max W");
    }

    #[test]
    fn importance_drops_20_percent_per_visit_and_is_exhausted_after_5() {
        let map = small();
        let i = map.index(Cell::new(1, 3)).unwrap(); // I = 0.75
        let mut v = VisitState::new(30);
        let expected = [0.75, 0.6, 0.45, 0.3, 0.15, 0.0, 0.0, 0.0];
        for (k, want) in expected.iter().enumerate() {
            assert!(
                (v.importance(&map, i) - want).abs() < 1e-6,
                "after {k} visits"
            );
            v.visit(i, k as u32);
        }
        assert_eq!(DEPLETION_VISITS, 5);
        assert_eq!(v.importance(&map, i), 0.0, "exactly 0, never negative");
    }

    #[test]
    fn merge_is_max_and_idempotent() {
        let mut a = VisitState::new(30);
        a.visit(3, 5);
        let mut b = a.clone();
        b.merge(3, Some(2), 0);
        assert_eq!(b.last_visit(3), Some(5));
        b.merge(3, Some(9), 4);
        b.merge(3, Some(9), 4);
        assert_eq!((b.last_visit(3), b.visits(3)), (Some(9), 4));
    }
}

mod reward {
    use super::*;

    #[test]
    fn unvisited_cell_pays_its_importance_visited_pays_idleness_share() {
        let map = small();
        let i = map.index(Cell::new(1, 1)).unwrap(); // I = 1
        let mut v = VisitState::new(30);
        assert_eq!(arrival_reward(&map, &v, i, 0), 1.0);
        v.visit(i, 0); // importance now 0.8
        assert!((arrival_reward(&map, &v, i, 15) - 0.8 * 15.0 / 30.0).abs() < 1e-6);
        assert_eq!(arrival_reward(&map, &v, i, 0), 0.0);
    }

    #[test]
    fn diagonal_travel_costs_a_tenth() {
        let map = small();
        let v = VisitState::new(30);
        let i = map.index(Cell::new(1, 1)).unwrap();
        assert!((travel_reward(&map, &v, i, 0, Move::SE) - 0.9).abs() < 1e-6);
        assert_eq!(travel_reward(&map, &v, i, 0, Move::S), 1.0);
    }

    #[test]
    fn mean_weighted_idleness_uses_initial_importance_over_water() {
        let map = small();
        let mut v = VisitState::new(30);
        // Water importances 1, 0.5, 0.75, 0.5, 1 → mean 0.75, W = 30.
        assert!((mean_weighted_idleness(&map, &v, 0) - 22.5).abs() < 1e-5);
        let i = map.index(Cell::new(1, 1)).unwrap();
        v.visit(i, 0);
        assert!((mean_weighted_idleness(&map, &v, 0) - (30.0 * 2.75) / 5.0).abs() < 1e-5);
    }
}

mod observation {
    use super::*;

    fn at(obs: &[f32], map: &Map, c: Cell) -> [f32; 3] {
        let plane = map.len();
        let i = map.index(c).unwrap();
        [obs[i], obs[plane + i], obs[2 * plane + i]]
    }

    #[test]
    fn each_value_follows_the_encoding() {
        let map = small();
        let mut v = VisitState::new(30);
        let visited = map.index(Cell::new(1, 2)).unwrap(); // I = 0.5
        v.visit(visited, 4);
        let boats = [
            BoatMark {
                cell: Cell::new(1, 1),
                dead: false,
            },
            BoatMark {
                cell: Cell::new(2, 3),
                dead: true,
            },
        ];
        let mut obs = vec![f32::NAN; observation_len(&map)];
        write_observation(&map, &v, 10, &boats, View::Shared, &mut obs).unwrap();
        assert_eq!(obs.len(), 3 * 4 * 5);
        assert_eq!(SHARED_ENCODING.name, "lakepatrol-rgb");
        for row in 0..4u8 {
            for col in 0..5u8 {
                let c = Cell::new(row, col);
                let got = at(&obs, &map, c);
                let want = if c == boats[0].cell {
                    AGENT_COLOURS[0]
                } else if c == boats[1].cell {
                    DEAD_COLOUR
                } else if !map.is_water(c) {
                    LAND_COLOUR
                } else if c == Cell::new(1, 2) {
                    // W = 6 of 30, current importance 0.5 × 0.8 = 0.4.
                    let g = 1.0 - (6.0 / 30.0) * 0.4;
                    [g, g, g]
                } else {
                    // Unvisited: W = max W, so the gray is 1 − I.
                    let i = map.importance_index(map.index(c).unwrap());
                    [1.0 - i; 3]
                };
                for k in 0..3 {
                    assert!(
                        (got[k] - want[k]).abs() < 1e-6,
                        "cell {c:?} channel {k}: {got:?} vs {want:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn ego_view_distinguishes_only_the_viewer() {
        let map = small();
        let v = VisitState::new(30);
        let boats = [
            BoatMark {
                cell: Cell::new(1, 1),
                dead: false,
            },
            BoatMark {
                cell: Cell::new(1, 3),
                dead: false,
            },
            BoatMark {
                cell: Cell::new(2, 1),
                dead: false,
            },
        ];
        let mut obs = vec![0.0; observation_len(&map)];
        write_observation(&map, &v, 0, &boats, View::Ego(1), &mut obs).unwrap();
        assert_eq!(at(&obs, &map, Cell::new(1, 3)), AGENT_COLOURS[0]);
        assert_eq!(at(&obs, &map, Cell::new(1, 1)), OTHER_BOAT_COLOUR);
        assert_eq!(at(&obs, &map, Cell::new(2, 1)), OTHER_BOAT_COLOUR);
    }

    #[test]
    fn wrong_buffer_length_writes_nothing() {
        let map = small();
        let mut obs = vec![7.0; observation_len(&map) - 1];
        assert!(
            write_observation(&map, &VisitState::new(30), 0, &[], View::Shared, &mut obs).is_none()
        );
        assert!(obs.iter().all(|&x| x == 7.0));
    }
}

mod paths_and_baselines {
    use super::*;

    #[test]
    fn path_goes_around_land() {
        let map = small();
        let mut dist = [0u16; onboard::no_heap::capacity::MAX_CELLS];
        distances_to(&map, Cell::new(2, 1), &mut dist);
        // (1,3) → (2,1): (1,3)→(1,2)→(2,1) is 2 steps (diagonal past the land cell).
        assert_eq!(dist[map.index(Cell::new(1, 3)).unwrap()], 2);
        assert_eq!(first_step(&map, Cell::new(1, 3), &dist), Some(Move::W));
        assert_eq!(first_step(&map, Cell::new(2, 1), &dist), None);
    }

    #[test]
    fn greedy_takes_the_best_legal_move_and_avoids_conflicts() {
        let map = small();
        let v = VisitState::new(30);
        // Boat 0 at (1,2): E → (1,3) pays 0.75, SE → (2,3) pays 1 − 0.1,
        // W → (1,1) pays 1, SW → (2,1) pays 0.5 − 0.1: it goes W.
        let boats = [BoatMark {
            cell: Cell::new(1, 2),
            dead: false,
        }];
        let mut out = [Move::Stay; 1];
        greedy_moves(&map, &v, 0, &boats, &mut out);
        assert_eq!(out[0], Move::W);
        // With boat 1 sitting in (1,1) (undecided when boat 0 chooses),
        // boat 0 takes SE instead; boat 1 must not take boat 0's target.
        let boats = [
            BoatMark {
                cell: Cell::new(1, 2),
                dead: false,
            },
            BoatMark {
                cell: Cell::new(1, 1),
                dead: false,
            },
        ];
        let mut out = [Move::Stay; 2];
        greedy_moves(&map, &v, 0, &boats, &mut out);
        assert_eq!(out[0], Move::SE);
        let t0 = Cell::new(1, 2).moved(out[0]).unwrap();
        let t1 = Cell::new(1, 1).moved(out[1]).unwrap();
        assert_ne!(t0, t1);
        assert!(map.is_water(t1));
        assert!(!(t1 == Cell::new(1, 2) && t0 == Cell::new(1, 1)), "no swap");
    }

    #[test]
    fn greedy_dead_boats_stay_and_block() {
        let map = small();
        let v = VisitState::new(30);
        let boats = [
            BoatMark {
                cell: Cell::new(1, 2),
                dead: false,
            },
            BoatMark {
                cell: Cell::new(1, 1),
                dead: true,
            },
        ];
        let mut out = [Move::N; 2];
        greedy_moves(&map, &v, 0, &boats, &mut out);
        assert_eq!(out[1], Move::Stay);
        assert_ne!(Cell::new(1, 2).moved(out[0]), Some(Cell::new(1, 1)));
    }

    #[test]
    fn lawn_mower_zones_split_the_water_evenly_and_are_swept() {
        let map = map14();
        for n in 1..=4usize {
            let starts: Vec<Cell> = map.deploy_cells()[..n].to_vec();
            let mut lm = LawnMower::new(&map, &starts);
            let mut all: Vec<usize> = (0..n)
                .flat_map(|b| lm.zone(b).collect::<Vec<_>>())
                .collect();
            let sizes: Vec<usize> = (0..n).map(|b| lm.zone(b).count()).collect();
            assert!(
                sizes.iter().max().unwrap() - sizes.iter().min().unwrap() <= 1,
                "{sizes:?}"
            );
            all.sort();
            all.dedup();
            assert_eq!(all.len(), map.water_count(), "zones cover the lake once");
            // Drive each boat alone (no other boats, no failures) for 200
            // steps: it reaches and covers its whole zone, never leaving water.
            let mut boats: Vec<BoatMark> = starts
                .iter()
                .map(|&c| BoatMark {
                    cell: c,
                    dead: false,
                })
                .collect();
            let mut seen: Vec<std::collections::HashSet<usize>> = vec![Default::default(); n];
            let mut out = vec![Move::Stay; n];
            for _ in 0..200 {
                lm.next_moves(&map, &boats, &mut out);
                for b in 0..n {
                    let next = map.target(boats[b].cell, out[b]);
                    assert!(
                        out[b] == Move::Stay || next.is_some(),
                        "boat {b} made an illegal move"
                    );
                    if let Some(c) = next {
                        boats[b].cell = c;
                    }
                    seen[b].insert(map.index(boats[b].cell).unwrap());
                }
            }
            for (b, swept) in seen.iter().enumerate() {
                for cell in lm.zone(b) {
                    assert!(
                        swept.contains(&cell),
                        "n={n}: boat {b} never swept cell {cell}"
                    );
                }
            }
        }
    }

    fn prefer(order: &[Move]) -> [f32; 8] {
        // Scores that rank `order` first to last, everything else lowest.
        let mut s = [-100.0f32; 8];
        for (rank, m) in order.iter().enumerate() {
            s[usize::from(m.code())] = 10.0 - rank as f32;
        }
        s
    }

    #[test]
    fn deconflict_lets_the_lower_id_keep_its_choice_and_the_other_take_its_next_best() {
        let map = small();
        // Both boats want (1,2); boat 0 gets it, boat 1 takes its second choice.
        let boats = [
            BoatMark {
                cell: Cell::new(1, 1),
                dead: false,
            },
            BoatMark {
                cell: Cell::new(1, 3),
                dead: false,
            },
        ];
        let scores = [prefer(&[Move::E]), prefer(&[Move::W, Move::S])];
        let mut out = [Move::Stay; 2];
        deconflict(&map, &boats, &scores, &mut out);
        assert_eq!(out, [Move::E, Move::S]);
    }

    #[test]
    fn deconflict_never_follows_never_enters_a_dead_boat_and_skips_illegal_moves() {
        let map = small();
        let boats = [
            BoatMark {
                cell: Cell::new(1, 1),
                dead: false,
            },
            BoatMark {
                cell: Cell::new(1, 2),
                dead: false,
            },
            BoatMark {
                cell: Cell::new(2, 3),
                dead: true,
            },
        ];
        // Boat 0's best is N (land), then E (boat 1's cell, undecided), then S.
        // Boat 1's best is SE (the dead boat), then W (boat 0's cell: boat 0
        // leaves it, but a boat never follows another in), then E.
        let scores = [
            prefer(&[Move::N, Move::E, Move::S]),
            prefer(&[Move::SE, Move::W, Move::E]),
            prefer(&[Move::N]),
        ];
        let mut out = [Move::Stay; 3];
        deconflict(&map, &boats, &scores, &mut out);
        assert_eq!(out, [Move::S, Move::E, Move::Stay]);
        // A boat whose only allowed targets are blocked stays; NaN is never chosen.
        let scores = [[f32::NAN; 8], prefer(&[Move::W])];
        let mut out = [Move::N; 2];
        deconflict(&map, &boats[..2], &scores, &mut out);
        assert_eq!(out[0], Move::Stay);
        assert_eq!(
            out[1],
            Move::E,
            "W is boat 0's cell (it stays); among equal scores the lowest legal action, E"
        );
    }
}
