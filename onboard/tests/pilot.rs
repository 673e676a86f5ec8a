//! The pilot: a usable model flies the boats through the conflict rule; a
//! missing, corrupt or mismatched model, or a network failing on a step,
//! hands the decision to the core's fallback instead of stopping the boat.

mod common;

use std::path::PathBuf;

use onboard::boat::model::{Expectations, ModelError, TractPolicy, load_pilot};
use onboard::no_heap::baseline::{LawnMower, deconflict, greedy_moves};
use onboard::no_heap::pilot::{Decision, FallbackKind, Pilot, PilotError, Situation};
use onboard::no_heap::policy::{Policy, QRow};
use onboard::no_heap::world::observation::{View, observation_len, write_observation};
use onboard::no_heap::world::{BoatMark, Map, VisitState};
use onboard::protocol::{Cell, Move};

fn model(name: &str) -> PathBuf {
    common::models_dir().join(format!("{name}.onnx"))
}

use common::map14;

/// Three boats on their deploy cells, some history of visits, step 7.
fn scene(map: &Map) -> (VisitState, Vec<BoatMark>) {
    let mut visits = VisitState::new(100);
    let boats: Vec<BoatMark> = map.deploy_cells()[..3]
        .iter()
        .map(|&cell| BoatMark { cell, dead: false })
        .collect();
    for (t, b) in boats.iter().enumerate() {
        visits.visit(map.index(b.cell).unwrap(), t as u32);
    }
    (visits, boats)
}

type IsReason = fn(&ModelError) -> bool;

#[test]
fn a_refused_model_gives_a_fallback_pilot_and_the_reason() {
    let map = map14();
    let (visits, boats) = scene(&map);
    let cut = std::env::temp_dir().join(format!("lakepatrol-pilot-{}.onnx", std::process::id()));
    let bytes = std::fs::read(model("ddql_n3")).unwrap();
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let cases: [(PathBuf, usize, IsReason); 3] = [
        (PathBuf::from("/nonexistent/ddql_n3.onnx"), 3, |e| {
            matches!(e, ModelError::Io { .. })
        }),
        (cut.clone(), 3, |e| matches!(e, ModelError::Onnx(_))),
        // A good model for another fleet size.
        (model("ddql_n3"), 2, |e| {
            matches!(e, ModelError::AgentsMismatch { model: 3, fleet: 2 })
        }),
    ];
    for (path, agents, is_reason) in cases {
        let (mut p, error) = load_pilot(
            &path,
            Expectations {
                map: &map,
                agents,
                mission_steps: 30,
            },
            FallbackKind::Greedy,
        );
        let error = error.expect("the model must be refused");
        assert!(is_reason(&error), "{}: {error}", path.display());
        assert!(!p.has_network());
        let fleet = &boats[..agents];
        let s = Situation {
            map: &map,
            visits: &visits,
            t: 7,
            boats: fleet,
            avoid: None,
        };
        let mut scratch = vec![0.0; p.scratch_len(&map)];
        let mut got = vec![Move::Stay; agents];
        assert!(matches!(
            p.decide(&s, &mut scratch, &mut got),
            Decision::Fallback(FallbackKind::Greedy)
        ));
        let mut want = vec![Move::Stay; agents];
        greedy_moves(&map, &visits, 7, fleet, &mut want);
        assert_eq!(got, want);
        assert!(got.iter().any(|&m| m != Move::Stay), "the boats patrol");
    }
    std::fs::remove_file(cut).ok();
}

/// A usable model decides through the network and the conflict rule: the
/// shared image for DDQL, one ego image per boat for the per-boat (IDQL)
/// layout; the reference computes the same by hand.
#[test]
fn a_usable_model_decides_through_the_network_and_the_conflict_rule() {
    let map = map14();
    let (visits, boats) = scene(&map);
    let expect = Expectations {
        map: &map,
        agents: 3,
        mission_steps: 30,
    };
    let one = observation_len(&map);
    for (name, per_boat) in [("ddql_n3", false), ("idql_n3", true)] {
        let (mut p, error) = load_pilot(&model(name), expect, FallbackKind::LawnMower);
        assert!(error.is_none(), "{error:?}");
        assert_eq!(p.scratch_len(&map), if per_boat { 3 * one } else { one });
        let s = Situation {
            map: &map,
            visits: &visits,
            t: 7,
            boats: &boats,
            avoid: None,
        };
        let mut scratch = vec![0.0; p.scratch_len(&map)];
        let mut got = [Move::Stay; 3];
        assert!(matches!(
            p.decide(&s, &mut scratch, &mut got),
            Decision::Network
        ));

        let mut reference = TractPolicy::load(&model(name), Some(expect)).unwrap();
        let mut obs = vec![0.0; p.scratch_len(&map)];
        for (i, image) in obs.chunks_exact_mut(one).enumerate() {
            let view = if per_boat { View::Ego(i) } else { View::Shared };
            write_observation(&map, &visits, 7, &boats, view, image).unwrap();
        }
        let mut q = [[0.0; 8]; 3];
        reference.q_values(&obs, &mut q).unwrap();
        let mut want = [Move::Stay; 3];
        deconflict(&map, &boats, &q, &mut want);
        assert_eq!(got, want, "{name}");
    }
}

/// A network that fails on the steps it is told to.
struct Flaky {
    fail_at: u32,
    calls: u32,
}

impl Policy for Flaky {
    type Error = &'static str;
    fn agents(&self) -> usize {
        2
    }
    fn observation_len(&self) -> usize {
        3 * 14 * 10
    }
    fn q_values(&mut self, _obs: &[f32], q: &mut [QRow]) -> Result<(), &'static str> {
        self.calls += 1;
        if self.calls == self.fail_at {
            return Err("accelerator on fire");
        }
        // Always prefer east, then south.
        for row in q.iter_mut() {
            *row = [0.0, 0.0, 2.0, 0.0, 1.0, 0.0, 0.0, 0.0];
        }
        Ok(())
    }
}

#[test]
fn a_step_the_network_fails_goes_to_the_fallback_and_the_next_is_the_networks() {
    let map = map14();
    let (visits, boats) = scene(&map);
    let boats = &boats[..2];
    let mut p = Pilot::network(
        Flaky {
            fail_at: 2,
            calls: 0,
        },
        FallbackKind::LawnMower,
    );
    let s = Situation {
        map: &map,
        visits: &visits,
        t: 3,
        boats,
        avoid: None,
    };
    let mut scratch = vec![0.0; p.scratch_len(&map)];
    let mut out = [Move::Stay; 2];
    assert_eq!(p.decide(&s, &mut scratch, &mut out), Decision::Network);

    let mut plan = LawnMower::new(&map, &boats.iter().map(|b| b.cell).collect::<Vec<Cell>>());
    let mut want = [Move::Stay; 2];
    plan.next_moves(&map, boats, &mut want);
    assert_eq!(
        p.decide(&s, &mut scratch, &mut out),
        Decision::NetworkFailed {
            fallback: FallbackKind::LawnMower,
            error: PilotError::Network("accelerator on fire"),
        }
    );
    assert_eq!(out, want, "the failed step is the lawn mower's");
    assert_eq!(p.decide(&s, &mut scratch, &mut out), Decision::Network);
}

#[test]
fn a_network_for_another_fleet_or_a_short_scratch_is_a_failed_step_not_a_panic() {
    let map = map14();
    let (visits, boats) = scene(&map);
    let mut p = Pilot::network(
        Flaky {
            fail_at: 0,
            calls: 0,
        },
        FallbackKind::Greedy,
    );
    let s = Situation {
        map: &map,
        visits: &visits,
        t: 3,
        boats: &boats,
        avoid: None,
    };
    let mut scratch = vec![0.0; p.scratch_len(&map)];
    let mut out = [Move::Stay; 3];
    assert!(matches!(
        p.decide(&s, &mut scratch, &mut out),
        Decision::NetworkFailed {
            error: PilotError::Fleet {
                network: 2,
                boats: 3
            },
            ..
        }
    ));
    let s2 = Situation {
        boats: &boats[..2],
        ..s
    };
    let mut out2 = [Move::Stay; 2];
    assert!(matches!(
        p.decide(&s2, &mut scratch[..10], &mut out2),
        Decision::NetworkFailed {
            error: PilotError::Scratch { .. },
            ..
        }
    ));
    let mut want = [Move::Stay; 2];
    greedy_moves(&map, &visits, 3, &boats[..2], &mut want);
    assert_eq!(out2, want);
}
