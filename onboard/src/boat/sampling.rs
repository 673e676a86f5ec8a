//! When the boat samples the water, and what it keeps (`[samples]` and
//! `[probes]` of `boat.toml`): the [`Sampler`] the boat's loop polls.
//!
//! * **En route**: a reading every `en_route_interval_ms` (the probes'
//!   own pace is the floor: a reading of five EZO circuits takes 4.5 s),
//!   whenever no other reading is under way and the boat has a fix.
//! * **Station**: once the boat has arrived in a cell its helm was sent to
//!   (this step's waypoint, or the last step's while it is still there)
//!   and has stayed `dwell_ms` (the autopilot holding position while the
//!   probes settle), one station sample for that arrival; a boat that
//!   stays put does not sample its cell again until it has left and come
//!   back. An arrival too late in the mission for the dwell has none.
//! * Every sample is tagged (boat, epoch, kind, seq, step, UTC, position,
//!   cell) and appended to the store, synced, before anything else is done
//!   with it; a store that refuses (full, a failing card) is said once and
//!   counted, and the patrol goes on.
//!
//! The probes are a [`Probes`] port: a reading is started and collected
//! later, so that seconds of I2C processing delays never stall the radio.
//! [`ProbesThread`] runs a [`WaterSensor`] on a thread of its own (the
//! boat's EZO circuits; asleep between readings that are more than a few
//! seconds apart), [`ProbesNow`] reads at once (a simulator's probes on
//! its own clock). UTC is the boat's clock, which `onboard run` requires
//! to be GNSS-disciplined (docs/deploy.md).

use std::sync::mpsc;
use std::time::Duration;

use protocol::Cell;

use crate::boat::config::SamplingSetup;
use crate::boat::store::{Store, StoreError};
use crate::no_heap::ports::WaterSensor;
use crate::no_heap::water::Reading;
use crate::no_heap::water::sample::{LatLonE7, Sample, SampleKind};

/// The probes as the boat's loop sees them: a reading started now and
/// collected when it is done.
pub trait Probes {
    /// Starts a reading at `now_ms`; `false` if one is still under way.
    fn start(&mut self, now_ms: u64) -> bool;
    /// The reading started, once it is done.
    fn collect(&mut self, now_ms: u64) -> Option<Reading>;
}

/// Probes read at once, on the caller's thread: a simulator's, whose
/// processing delays pass on its own clock. `before` runs first (a
/// simulator puts the probes in the water at the boat's place and time).
pub struct ProbesNow<S> {
    sensor: S,
    before: Option<Box<dyn FnMut(u64)>>,
    done: Option<Reading>,
}

impl<S: WaterSensor> ProbesNow<S> {
    pub fn new(sensor: S) -> Self {
        ProbesNow {
            sensor,
            before: None,
            done: None,
        }
    }

    /// With `before` called at the start of every reading.
    pub fn before_each(mut self, before: Box<dyn FnMut(u64)>) -> Self {
        self.before = Some(before);
        self
    }
}

impl<S: WaterSensor> Probes for ProbesNow<S> {
    fn start(&mut self, now_ms: u64) -> bool {
        if self.done.is_some() {
            return false;
        }
        if let Some(f) = self.before.as_mut() {
            f(now_ms);
        }
        self.done = Some(self.sensor.read());
        true
    }

    fn collect(&mut self, _now_ms: u64) -> Option<Reading> {
        self.done.take()
    }
}

/// How long the probes' thread waits for the next request before it puts
/// the circuits to sleep.
pub const SLEEP_AFTER: Duration = Duration::from_secs(5);

/// Probes on a thread of their own: the boat's real circuits, whose
/// readings take seconds.
pub struct ProbesThread {
    requests: mpsc::Sender<()>,
    readings: mpsc::Receiver<Reading>,
    busy: bool,
}

impl ProbesThread {
    /// Moves `sensor` onto a thread; it reads on request and sleeps after
    /// [`SLEEP_AFTER`] without one. The thread ends with this handle.
    pub fn spawn<S: WaterSensor + Send + 'static>(mut sensor: S) -> std::io::Result<ProbesThread> {
        let (requests, rx) = mpsc::channel::<()>();
        let (tx, readings) = mpsc::channel();
        std::thread::Builder::new()
            .name("probes".into())
            .spawn(move || {
                let mut awake = false;
                loop {
                    let request = if awake {
                        match rx.recv_timeout(SLEEP_AFTER) {
                            Err(mpsc::RecvTimeoutError::Timeout) => {
                                sensor.sleep();
                                rx.recv().ok()
                            }
                            other => other.ok(),
                        }
                    } else {
                        rx.recv().ok()
                    };
                    if request.is_none() || tx.send(sensor.read()).is_err() {
                        return;
                    }
                    awake = true;
                }
            })?;
        Ok(ProbesThread {
            requests,
            readings,
            busy: false,
        })
    }
}

impl Probes for ProbesThread {
    fn start(&mut self, _now_ms: u64) -> bool {
        if self.busy {
            return false;
        }
        self.busy = self.requests.send(()).is_ok();
        self.busy
    }

    fn collect(&mut self, _now_ms: u64) -> Option<Reading> {
        let r = self.readings.try_recv().ok()?;
        self.busy = false;
        Some(r)
    }
}

/// Where the boat is as a sample is started.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Where {
    /// The cell of the boat's fix (`None`: no fix).
    pub cell: Option<Cell>,
    /// The fix itself, when the vessel gives one.
    pub position: Option<LatLonE7>,
}

/// What the sampler has done, for the once-a-step line and the end.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SampleCounts {
    pub station: u32,
    pub en_route: u32,
    /// Readings the store refused (full, or failing).
    pub refused: u32,
    /// Readings not started for want of a fix.
    pub no_fix: u32,
}

#[derive(Debug, Clone, Copy)]
struct Pending {
    kind: SampleKind,
    step: u32,
    cell: Cell,
    position: Option<LatLonE7>,
    utc_ms: u64,
}

/// The boat's sampling.
pub struct Sampler {
    setup: SamplingSetup,
    store: Store,
    boat: u8,
    epoch: u16,
    probes: Option<Box<dyn Probes>>,
    pending: Option<Pending>,
    last_en_route_ms: Option<u64>,
    /// The helm's waypoints: this step's and the one before.
    waypoints: [Option<(u32, Cell)>; 2],
    /// The cell the boat arrived in (a waypoint), since when, and whether
    /// its station sample was taken.
    arrived: Option<(Cell, u64, bool)>,
    counts: SampleCounts,
    refusal_said: bool,
    /// The last station sample stored, until [`Sampler::take_station`].
    last_station: Option<Sample>,
}

impl std::fmt::Debug for Sampler {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Sampler")
            .field("store", &self.store.path())
            .field("counts", &self.counts)
            .finish_non_exhaustive()
    }
}

impl Sampler {
    /// Opens the store of `setup` for `boat` in this boot's `epoch`;
    /// returns the sampler and what opening found, in sentences to log.
    pub fn open(
        setup: &SamplingSetup,
        boat: u8,
        epoch: u16,
    ) -> Result<(Sampler, Vec<String>), StoreError> {
        let opened = Store::open(&setup.store_file, setup.limit_bytes)?;
        let mut notes = vec![format!(
            "sample store {}: {} records, {} station samples not yet acknowledged by the shore",
            setup.store_file.display(),
            opened.records,
            opened.store.unacknowledged().count()
        )];
        if opened.torn_bytes > 0 {
            notes.push(format!(
                "sample store {}: {} bytes after the last whole record (a power cut mid-write) dropped",
                setup.store_file.display(),
                opened.torn_bytes
            ));
        }
        if opened.unreadable > 0 {
            notes.push(format!(
                "sample store {}: {} records of a layout this boat does not read skipped",
                setup.store_file.display(),
                opened.unreadable
            ));
        }
        Ok((
            Sampler {
                setup: setup.clone(),
                store: opened.store,
                boat,
                epoch,
                probes: None,
                pending: None,
                last_en_route_ms: None,
                waypoints: [None; 2],
                arrived: None,
                counts: SampleCounts::default(),
                refusal_said: false,
                last_station: None,
            },
            notes,
        ))
    }

    /// The probes this sampler reads.
    pub fn set_probes(&mut self, probes: Box<dyn Probes>) {
        self.probes = Some(probes);
    }

    pub fn has_probes(&self) -> bool {
        self.probes.is_some()
    }

    /// The station sample stored since the last call, if any (the boat
    /// tells its values to the ground station).
    pub fn take_station(&mut self) -> Option<Sample> {
        self.last_station.take()
    }

    pub fn counts(&self) -> SampleCounts {
        self.counts
    }

    pub fn store(&self) -> &Store {
        &self.store
    }

    /// One turn at `now_ms` in mission step `step`: a reading under way
    /// collected and stored, then a station sample started if one is due,
    /// else an en-route one. `waypoint` is the agent's last (step, cell).
    /// Returns sentences to log (a store that refused, said once).
    pub fn poll(
        &mut self,
        now_ms: u64,
        step: u32,
        waypoint: Option<(u32, Cell)>,
        here: Where,
    ) -> Vec<String> {
        let mut notes = Vec::new();
        let Some(probes) = self.probes.as_mut() else {
            return notes;
        };
        if let Some(p) = self.pending
            && let Some(reading) = probes.collect(now_ms)
        {
            self.pending = None;
            let sample = Sample {
                kind: p.kind,
                boat: self.boat,
                epoch: self.epoch,
                seq: self.store.next_seq(self.epoch, p.kind),
                step: p.step,
                utc_ms: Some(p.utc_ms),
                position: p.position,
                cell: p.cell,
                reading,
            };
            match self.store.append(&sample) {
                Ok(()) => match p.kind {
                    SampleKind::Station => {
                        self.counts.station += 1;
                        self.last_station = Some(sample);
                    }
                    SampleKind::EnRoute => self.counts.en_route += 1,
                },
                Err(e) => {
                    self.counts.refused += 1;
                    if !self.refusal_said {
                        self.refusal_said = true;
                        notes.push(format!("SAMPLES NOT STORED: {e}; the patrol goes on"));
                    }
                }
            }
        }
        // Arrival: in one of the helm's last two waypoints, since when.
        if waypoint.is_some() && waypoint != self.waypoints[0] {
            self.waypoints = [waypoint, self.waypoints[0]];
        }
        let at_waypoint = here
            .cell
            .filter(|&c| self.waypoints.iter().flatten().any(|&(_, w)| w == c));
        self.arrived = match (self.arrived, at_waypoint) {
            (Some(a), Some(c)) if a.0 == c => Some(a),
            (_, Some(c)) => Some((c, now_ms, false)),
            _ => None,
        };
        if self.pending.is_some() {
            return notes;
        }
        let Some(cell) = here.cell else {
            self.counts.no_fix += 1;
            return notes;
        };
        let station_due = self.arrived.is_some_and(|(_, since, taken)| {
            !taken && now_ms.saturating_sub(since) >= self.setup.dwell_ms
        });
        let en_route_due = self
            .last_en_route_ms
            .is_none_or(|t| now_ms.saturating_sub(t) >= self.setup.en_route_interval_ms);
        let kind = if station_due {
            SampleKind::Station
        } else if en_route_due {
            SampleKind::EnRoute
        } else {
            return notes;
        };
        if probes.start(now_ms) {
            self.pending = Some(Pending {
                kind,
                step,
                cell,
                position: here.position,
                utc_ms: now_ms,
            });
            match kind {
                SampleKind::Station => {
                    if let Some(a) = self.arrived.as_mut() {
                        a.2 = true;
                    }
                }
                SampleKind::EnRoute => self.last_en_route_ms = Some(now_ms),
            }
        }
        notes
    }
}

/// The EZO circuits of `[probes]` on the Pi's I2C bus (`linux-embedded-hal`'s
/// `I2cdev` on `probes.bus`, its `Delay`), read on a thread of their own.
#[cfg(feature = "linux-hal")]
pub fn open_probes(
    setup: &crate::boat::config::ProbesSetup,
) -> Result<ProbesThread, crate::boat::error::BoatError> {
    use crate::no_heap::water::ezo::Ezo;
    let refused = |reason: String| crate::boat::error::BoatError::Probes {
        bus: setup.bus.clone(),
        reason,
    };
    let bus = linux_embedded_hal::I2cdev::new(&setup.bus).map_err(|e| {
        refused(format!(
            "{e} (is I2C enabled: dtparam=i2c_arm=on, and the user in group i2c?)"
        ))
    })?;
    let mut ezo = Ezo::new(bus, linux_embedded_hal::Delay);
    for c in &setup.circuits {
        ezo = ezo.with(*c);
    }
    ProbesThread::spawn(ezo).map_err(|e| refused(format!("cannot start the probes' thread: {e}")))
}
