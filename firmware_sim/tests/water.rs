//! The ground-truth water and the simulated EZO circuits: seeded and
//! repeatable, within physical bounds, blooms that do what they are
//! specified to (lower oxygen at their centre, appear and fade, drift
//! downwind, measured on the field itself), and the boat's own EZO driver
//! reading the truth through the simulated bus within the datasheets'
//! accuracy.

use firmware_sim::ezo_sim::{SimBus, SimFault, accuracy, all_circuits};
use firmware_sim::water::{Truth, WaterSpec, bloom_effect};
use onboard::no_heap::ports::WaterSensor;
use onboard::no_heap::water::ezo::{Ezo, Fault};
use onboard::no_heap::water::{PARAMETERS, Parameter, Quality};

const W: f64 = 15_400.0;
const H: f64 = 11_000.0;

#[test]
fn the_same_seed_is_the_same_lake_and_another_is_not() {
    let a = Truth::new(W, H, WaterSpec::new(3));
    let b = Truth::new(W, H, WaterSpec::new(3));
    let c = Truth::new(W, H, WaterSpec::new(4));
    for p in Parameter::ALL {
        let (x, y, t) = (4000.0, 5000.0, 9000.0);
        assert_eq!(a.value(p, x, y, t), b.value(p, x, y, t));
        assert_ne!(a.value(p, x, y, t), c.value(p, x, y, t));
    }
}

#[test]
fn the_water_stays_physical_everywhere() {
    for seed in 0..20 {
        let truth = Truth::new(W, H, WaterSpec::new(seed));
        for t in [0.0, 6000.0, 13_500.0, 27_000.0] {
            for (i, v) in truth
                .grid(Parameter::DissolvedOxygen, 40, 40, 400.0, t)
                .iter()
                .enumerate()
            {
                assert!(*v >= 0.0 && *v < 15.0, "seed {seed} cell {i}: DO {v}");
            }
            for v in truth.grid(Parameter::Ph, 40, 40, 400.0, t) {
                assert!((0.0..=14.0).contains(&v));
            }
        }
    }
}

#[test]
fn a_bloom_lowers_oxygen_at_its_centre_at_its_peak_and_is_gone_after() {
    let spec = WaterSpec::new(7);
    let truth = Truth::new(W, H, spec.clone());
    // The same lake without blooms: the waves are drawn first, so the
    // background is the same.
    let calm = Truth::new(W, H, WaterSpec { blooms: 0, ..spec });
    for b in truth.blooms() {
        let peak = (b.start_s + b.end_s) / 2.0;
        let (x, y) = truth.bloom_centre(b, peak);
        let p = Parameter::DissolvedOxygen;
        let drop = calm.value(p, x, y, peak) - truth.value(p, x, y, peak);
        // At least its full effect (another bloom may add to it), unless
        // the water ran out of oxygen first.
        assert!(
            drop >= -bloom_effect(p) - 1e-9 || truth.value(p, x, y, peak) == 0.0,
            "drop {drop}"
        );
        let ph_rise =
            truth.value(Parameter::Ph, x, y, peak) - calm.value(Parameter::Ph, x, y, peak);
        assert!(
            ph_rise >= bloom_effect(Parameter::Ph) - 1e-9
                || truth.value(Parameter::Ph, x, y, peak) == 14.0
        );
        assert_eq!(b.strength(b.start_s), 0.0);
        assert_eq!(b.strength(b.end_s + 1.0), 0.0);
        assert!((b.strength(peak) - 1.0).abs() < 1e-12);
    }
}

#[test]
fn a_bloom_drifts_downwind_at_its_speed() {
    // Wind to the east (90°) at 0.2 m/s: the oxygen minimum, found on the
    // field, moves east by 0.2 m/s × Δt and not north or south.
    let spec = WaterSpec {
        blooms: 1,
        wind_deg: 90.0,
        drift_m_per_s: 0.2,
        ..WaterSpec::new(11)
    };
    let truth = Truth::new(W, H, spec.clone());
    let calm = Truth::new(W, H, WaterSpec { blooms: 0, ..spec });
    let b = truth.blooms()[0];
    let minimum = |t: f64| {
        let mut best = (f64::INFINITY, 0.0, 0.0);
        for i in 0..400 {
            for j in 0..300 {
                let (x, y) = (i as f64 * 50.0, j as f64 * 50.0);
                let d = truth.value(Parameter::DissolvedOxygen, x, y, t)
                    - calm.value(Parameter::DissolvedOxygen, x, y, t);
                if d < best.0 {
                    best = (d, x, y);
                }
            }
        }
        (best.1, best.2)
    };
    let t1 = b.start_s + 0.3 * (b.end_s - b.start_s);
    let t2 = b.start_s + 0.7 * (b.end_s - b.start_s);
    let (x1, y1) = minimum(t1);
    let (x2, y2) = minimum(t2);
    let expected = 0.2 * (t2 - t1);
    assert!(
        (x2 - x1 - expected).abs() <= 100.0,
        "moved {} m east, expected {expected}",
        x2 - x1
    );
    assert!((y2 - y1).abs() <= 100.0, "moved {} m north-south", y2 - y1);
}

fn water(truth: &Truth, x: f64, y: f64, t: f64) -> [f64; PARAMETERS] {
    Parameter::ALL.map(|p| truth.value(p, x, y, t))
}

#[test]
fn the_boats_driver_reads_the_simulated_lake_within_the_datasheets_accuracy() {
    let truth = Truth::new(W, H, WaterSpec::new(5));
    let bus = SimBus::new(&all_circuits(), 1);
    let mut ezo = Ezo::new(bus.clone(), bus.delay());
    for c in all_circuits() {
        ezo = ezo.with(c);
    }
    let mut worst = [0.0f64; PARAMETERS];
    for k in 0..200 {
        let (x, y, t) = (
            500.0 + 70.0 * k as f64,
            300.0 + 50.0 * k as f64,
            100.0 * k as f64,
        );
        let w = water(&truth, x, y, t);
        bus.set_water(w);
        let r = ezo.read();
        for p in Parameter::ALL {
            let m = r.get(p);
            assert_eq!(
                m.quality,
                Quality::Ok,
                "{p:?} at step {k}: {:?}",
                ezo.fault(p)
            );
            // Four standard deviations of the noise (accuracy is two), plus
            // the reply's resolution.
            let err = (f64::from(m.value) - w[p.index()]).abs();
            worst[p.index()] = worst[p.index()].max(err / accuracy(p, w[p.index()]));
            assert!(
                err <= 2.0 * accuracy(p, w[p.index()]) + 0.006,
                "{p:?}: {err}"
            );
        }
    }
    // Noise is there: no parameter read back exactly.
    assert!(worst.iter().all(|&w| w > 0.0), "{worst:?}");
    // One reading takes the datasheets' delays: 600 + (300 + 900) + (300 + 600) + 900 + (300 + 600).
    let before = bus.now_ms();
    ezo.read();
    assert_eq!(bus.now_ms() - before, 4500);
}

#[test]
fn simulated_faults_reach_the_driver_as_real_ones_would() {
    let bus = SimBus::new(&all_circuits(), 2);
    bus.set_water([20.0, 7.0, 8.0, 200.0, 250.0]);
    let mut ezo = Ezo::new(bus.clone(), bus.delay());
    for c in all_circuits() {
        ezo = ezo.with(c);
    }
    bus.set_fault(Parameter::DissolvedOxygen, Some(SimFault::Nak));
    bus.set_fault(Parameter::Orp, Some(SimFault::NoData));
    let r = ezo.read();
    assert_eq!(
        r.get(Parameter::DissolvedOxygen).quality,
        Quality::SensorError
    );
    assert!(matches!(
        ezo.fault(Parameter::DissolvedOxygen),
        Some(Fault::Bus(_))
    ));
    assert_eq!(ezo.fault(Parameter::Orp), Some(Fault::NoData));
    assert_eq!(r.get(Parameter::Ph).quality, Quality::Ok);
    // Asleep, each circuit takes its first command as a wake-up: the
    // driver asks again and reads every healthy one.
    bus.set_fault(Parameter::DissolvedOxygen, None);
    bus.set_fault(Parameter::Orp, None);
    ezo.sleep();
    let r = ezo.read();
    assert!(r.iter().all(|(_, m)| m.quality == Quality::Ok), "{r:?}");
    // Water the probe is not in (NaN truth) is "no data", never a number.
    bus.set_water([20.0, f64::NAN, 8.0, 200.0, 250.0]);
    assert_eq!(ezo.read().get(Parameter::Ph).quality, Quality::SensorError);
}

#[test]
fn the_truth_pictures_say_what_they_show() {
    let file = shore::maps::load("ypacarai_14x10").unwrap();
    let cell = f64::from(file.map.cell_size_m());
    let truth = Truth::new(
        file.map.cols() as f64 * cell,
        file.map.rows() as f64 * cell,
        WaterSpec::new(0),
    );
    let dir = std::env::temp_dir().join(format!("lakepatrol-water-{}", std::process::id()));
    let written = firmware_sim::water::write_pictures(
        &dir,
        &file.map,
        "ypacarai_14x10",
        &truth,
        &[Parameter::DissolvedOxygen, Parameter::Ph],
    )
    .unwrap();
    assert_eq!(written.len(), 6);
    let middle = std::fs::read_to_string(dir.join("truth_do_1.svg")).unwrap();
    for text in [
        "True dissolved oxygen at 3.8 h of 7.5 h",
        "dissolved oxygen, mg/L",
        "bloom centre (2)",
        "land",
        "2.2 km (2 cells)",
        "water seed 0",
    ] {
        assert!(middle.contains(text), "{text:?} not in the picture");
    }
    // Before any bloom: no centre is marked.
    assert!(
        !std::fs::read_to_string(dir.join("truth_do_0.svg"))
            .unwrap()
            .contains("bloom centre")
    );
    std::fs::remove_dir_all(dir).unwrap();
}
