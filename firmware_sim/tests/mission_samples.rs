//! A mission whose boats sample the simulated water: the same patrol as
//! without probes, station and en-route samples in every boat's store,
//! each read by the boat's own EZO driver from the truth at its cell and
//! time within the datasheet's accuracy, and the dock sync's tables.

mod common;

use firmware_sim::ezo_sim::accuracy;
use firmware_sim::mission::{MissionSpec, PolicySpec, mission_water, run_inprocess, store_name};
use onboard::boat::store::{self, Record};
use onboard::no_heap::pilot::FallbackKind;
use onboard::no_heap::water::Parameter;
use onboard::no_heap::water::sample::SampleKind;

#[test]
fn sampling_boats_patrol_as_before_and_store_what_the_water_is() {
    let map = common::map14();
    let spec = MissionSpec::new(3, PolicySpec::Baseline(FallbackKind::Greedy), 5);
    let plain = run_inprocess(map.clone(), &spec).unwrap();
    let dir =
        std::env::temp_dir().join(format!("lakepatrol-mission-samples-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let sampling = MissionSpec {
        samples: Some(dir.join("boats")),
        ..spec.clone()
    };
    let report = run_inprocess(map.clone(), &sampling).unwrap();
    assert_eq!(report.reward, plain.reward);
    assert_eq!(report.trajectories, plain.trajectories);
    let truth = mission_water(&map, &sampling);
    let cell_m = f64::from(map.cell_size_m());
    for i in 0..3 {
        let records = store::read(&dir.join("boats").join(store_name(i)))
            .unwrap()
            .records;
        let samples: Vec<_> = records
            .iter()
            .filter_map(|r| match r {
                Record::Sample(s) => Some(*s),
                Record::Ack(_) => None,
            })
            .collect();
        let station = samples
            .iter()
            .filter(|s| s.kind == SampleKind::Station)
            .count();
        // Most steps end in a new cell: a station sample each, after the dwell.
        assert!(
            (15..=31).contains(&station),
            "boat {i}: {station} station samples"
        );
        assert!(samples.len() > station, "boat {i}: no en-route samples");
        for s in &samples {
            assert_eq!((s.boat, s.epoch), (i as u8, 1));
            // The simulator's clock starts at 0 (t0_ms = 0), which the
            // sample's layout reads back as "no time".
            let t_s = (s.utc_ms.unwrap_or(0) - sampling.timing.t0_ms) as f64 / 1000.0;
            let (x, y) = (
                (f64::from(s.cell.col) + 0.5) * cell_m,
                (f64::from(s.cell.row) + 0.5) * cell_m,
            );
            for p in Parameter::ALL {
                let want = truth.value(p, x, y, t_s);
                let got = f64::from(s.reading.ok(p).unwrap_or_else(|| panic!("{p:?} of {s:?}")));
                // Four standard deviations of the probe's noise, plus the
                // error of compensating for the RTD's reading rather than
                // the water's (docs/environment.md: 0.003 pH/°C, 2 %/°C for
                // DO and EC; the RTD within four of its own), plus the
                // reply's resolution.
                let rtd = 2.0 * accuracy(Parameter::Temperature, 30.0);
                let per_degree = match p {
                    Parameter::Ph => 0.003,
                    Parameter::DissolvedOxygen | Parameter::Conductivity => 0.02 * want.abs(),
                    _ => 0.0,
                };
                let slack = 2.0 * accuracy(p, want) + per_degree * rtd + 0.01;
                assert!(
                    (got - want).abs() <= slack,
                    "boat {i} {p:?}: {got} against {want}"
                );
            }
        }
    }
    // The simulator's command: the dock sync's tables beside the pictures.
    let out = dir.join("mission");
    let written = report
        .write_folder_with_samples(&out, "ypacarai_14x10", &map, &dir.join("boats"))
        .unwrap();
    for f in [
        "samples.csv",
        "samples.geojson",
        "map_do.svg",
        "map_do_sd.svg",
        "index.html",
    ] {
        assert!(written.iter().any(|p| p.ends_with(f)), "{f} not written");
    }
    let index = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(index.contains("samples.csv, samples.geojson") && index.contains("map_do.svg"));
    // The same mission of boat processes stores the same samples, byte
    // for byte: the same probes, water and noise on the same lock-step.
    let processes = MissionSpec {
        samples: Some(dir.join("processes")),
        ..spec.clone()
    };
    let loopback = firmware_sim::loopback::Loopback {
        sim_boat: firmware_sim::loopback::default_sim_boat(),
        map_dir: shore::maps::resolve("ypacarai_14x10"),
        workdir: dir.join("processes"),
        restart: None,
        mavlink: false,
        autopilot_outage: None,
    };
    if loopback.sim_boat.is_file() {
        let by_process =
            firmware_sim::loopback::run_processes(map.clone(), &processes, &loopback).unwrap();
        assert_eq!(by_process.trajectories, report.trajectories);
        for i in 0..3 {
            let a = std::fs::read(dir.join("boats").join(store_name(i))).unwrap();
            let b = std::fs::read(dir.join("processes").join(store_name(i))).unwrap();
            assert!(
                a == b,
                "boat {i}: the processes' store differs ({} against {} bytes)",
                b.len(),
                a.len()
            );
        }
    } else {
        assert!(std::env::var_os("CI").is_none(), "sim_boat is not built");
        eprintln!("SKIPPED: sim_boat is not built");
    }
    std::fs::remove_dir_all(dir).unwrap();
}
