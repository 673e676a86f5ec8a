//! When the boat samples: en route at its interval, one station sample per
//! arrival in a waypoint's cell after the dwell, none without a fix, every
//! sample tagged and stored before it counts, and a full store said once
//! while the patrol goes on.

use std::cell::RefCell;
use std::rc::Rc;

use onboard::boat::config::SamplingSetup;
use onboard::boat::sampling::{Probes, Sampler, Where};
use onboard::boat::store::{self, Record, SAMPLE_RECORD_LEN};
use onboard::no_heap::water::sample::{LatLonE7, SampleKind};
use onboard::no_heap::water::{Measurement, Parameter, Reading};
use protocol::Cell;

/// Probes whose reading takes `takes_ms`, each reading's temperature its
/// start time in seconds (so a sample says when it was started).
struct Clockwork {
    takes_ms: u64,
    started: Option<u64>,
    starts: Rc<RefCell<Vec<u64>>>,
}

impl Probes for Clockwork {
    fn start(&mut self, now_ms: u64) -> bool {
        if self.started.is_some() {
            return false;
        }
        self.started = Some(now_ms);
        self.starts.borrow_mut().push(now_ms);
        true
    }
    fn collect(&mut self, now_ms: u64) -> Option<Reading> {
        let t = self.started?;
        if now_ms < t + self.takes_ms {
            return None;
        }
        self.started = None;
        let mut r = Reading::NONE_FITTED;
        let started_s = (t / 1000) as f32;
        r.set(
            Parameter::Temperature,
            Measurement::checked(Parameter::Temperature, started_s),
        );
        Some(r)
    }
}

fn setup(dir: &str, limit_bytes: u64) -> SamplingSetup {
    let d = std::env::temp_dir().join(format!("lakepatrol-sampling-{}-{dir}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    SamplingSetup {
        store_file: d.join("boat.store"),
        limit_bytes,
        en_route_interval_ms: 10_000,
        dwell_ms: 60_000,
    }
}

fn sampler(s: &SamplingSetup, takes_ms: u64) -> (Sampler, Rc<RefCell<Vec<u64>>>) {
    let (mut sampler, notes) = Sampler::open(s, 3, 9).unwrap();
    assert!(notes[0].contains("0 records"), "{notes:?}");
    let starts = Rc::new(RefCell::new(Vec::new()));
    sampler.set_probes(Box::new(Clockwork {
        takes_ms,
        started: None,
        starts: starts.clone(),
    }));
    (sampler, starts)
}

const A: Cell = Cell { row: 2, col: 3 };
const B: Cell = Cell { row: 2, col: 4 };

fn at(cell: Cell) -> Where {
    Where {
        cell: Some(cell),
        position: LatLonE7::new(-252_900_000, -573_100_000),
    }
}

fn stored(s: &SamplingSetup) -> Vec<onboard::no_heap::water::sample::Sample> {
    store::read(&s.store_file)
        .unwrap()
        .records
        .into_iter()
        .filter_map(|r| match r {
            Record::Sample(s) => Some(s),
            Record::Ack(_) => None,
        })
        .collect()
}

#[test]
fn one_station_sample_per_arrival_after_the_dwell_and_en_route_between() {
    let s = setup("rules", 1 << 20);
    let (mut sampler, starts) = sampler(&s, 4_500);
    // Step 0: sent to B, in A for 100 s, then in B for 300 s; polled every 5 s.
    let mut t = 0;
    while t <= 400_000 {
        let here = if t < 100_000 { at(A) } else { at(B) };
        sampler.poll(t, 0, Some((0, B)), here);
        t += 5_000;
    }
    // Step 1: told to stay in B: the same arrival, no second station sample.
    while t <= 800_000 {
        sampler.poll(t, 1, Some((1, B)), at(B));
        t += 5_000;
    }
    let samples = stored(&s);
    let station: Vec<_> = samples
        .iter()
        .filter(|x| x.kind == SampleKind::Station)
        .collect();
    assert_eq!(station.len(), 1, "{station:?}");
    // Arrived at 100 s; the dwell ends at 160 s; started at the first poll
    // then (a reading started at 160 s and not still under way).
    let started = starts.borrow();
    let station_start = station[0]
        .reading
        .ok(Parameter::Temperature)
        .expect("the start time") as u64;
    assert!((160..=165).contains(&station_start), "{station_start}");
    assert!(started.contains(&(station_start * 1000)));
    assert_eq!(
        (station[0].cell, station[0].step, station[0].seq),
        (B, 0, 0)
    );
    assert_eq!((station[0].boat, station[0].epoch), (3, 9));
    assert_eq!(station[0].utc_ms, Some(station_start * 1000));
    assert!(station[0].position.is_some());
    // En route: at least every 10 s while no reading is under way, numbered
    // from 0 without gaps.
    let en_route: Vec<u32> = samples
        .iter()
        .filter(|x| x.kind == SampleKind::EnRoute)
        .map(|x| x.seq)
        .collect();
    assert!(en_route.len() >= 70, "{}", en_route.len());
    assert!(en_route.iter().enumerate().all(|(i, &q)| q == i as u32));
    assert!(started.windows(2).all(|w| w[1] - w[0] >= 5_000));
    assert_eq!(sampler.counts().station, 1);
}

#[test]
fn an_arrival_in_the_last_steps_waypoint_counts_and_leaving_ends_it() {
    // The simulator's boats reach their cell at the step's end: the boat
    // is in the last step's waypoint when the next step has begun.
    let s = setup("previous", 1 << 20);
    let (mut sampler, _) = sampler(&s, 0);
    sampler.poll(0, 0, Some((0, A)), at(B));
    sampler.poll(1_000, 1, Some((1, B)), at(A));
    // In A (step 0's waypoint) since 1 s; gone at 30 s: no station sample.
    sampler.poll(30_000, 1, Some((1, B)), at(Cell::new(5, 5)));
    sampler.poll(90_000, 1, Some((1, B)), at(Cell::new(5, 5)));
    assert_eq!(sampler.counts().station, 0);
    // Back in B (step 1's waypoint) for the dwell: one.
    for t in (100_000..=200_000).step_by(10_000) {
        sampler.poll(t, 1, Some((1, B)), at(B));
    }
    assert_eq!(sampler.counts().station, 1);
}

#[test]
fn no_fix_no_sample() {
    let s = setup("nofix", 1 << 20);
    let (mut sampler, starts) = sampler(&s, 0);
    for t in (0..100_000).step_by(10_000) {
        sampler.poll(t, 0, Some((0, A)), Where::default());
    }
    assert!(starts.borrow().is_empty());
    assert_eq!(sampler.counts().no_fix, 10);
    assert!(stored(&s).is_empty());
}

#[test]
fn a_full_store_is_said_once_and_the_sampler_goes_on() {
    // Room for 100 records; en route stops at nine tenths.
    let s = setup("full", 100 * SAMPLE_RECORD_LEN as u64);
    let (mut sampler, _) = sampler(&s, 0);
    let mut said = Vec::new();
    for k in 0..200u64 {
        said.extend(sampler.poll(k * 10_000, 0, Some((0, A)), at(B)));
    }
    assert_eq!(said.len(), 1, "{said:?}");
    assert!(
        said[0].starts_with("SAMPLES NOT STORED: sample store"),
        "{}",
        said[0]
    );
    let c = sampler.counts();
    assert_eq!(c.en_route, 90);
    assert!(c.refused > 0);
    assert_eq!(stored(&s).len(), 90);
}

#[test]
fn numbering_goes_on_across_a_reboot() {
    let s = setup("reboot", 1 << 20);
    {
        let (mut sampler, _) = sampler(&s, 0);
        for k in 0..5u64 {
            sampler.poll(k * 10_000, 0, Some((0, A)), at(B));
        }
    }
    let (mut sampler, notes) = Sampler::open(&s, 3, 9).unwrap();
    // The fifth reading was under way when the boat went down: not stored.
    assert!(notes[0].contains("4 records"), "{notes:?}");
    sampler.set_probes(Box::new(Clockwork {
        takes_ms: 0,
        started: None,
        starts: Rc::default(),
    }));
    sampler.poll(100_000, 0, Some((0, A)), at(B));
    sampler.poll(110_000, 0, Some((0, A)), at(B));
    let seqs: Vec<u32> = stored(&s).iter().map(|x| x.seq).collect();
    assert_eq!(seqs, [0, 1, 2, 3, 4]);
}
