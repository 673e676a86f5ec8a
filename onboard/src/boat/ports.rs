//! What the boat's loop asks of its radio and its vessel beyond the
//! agent's ports (`no_heap::ports`): a radio's own counters, and a
//! vessel's time to read and send and, when it is one, the MAVLink
//! autopilot behind it. Every radio and vessel a boat runs on implements
//! these: the Linux links, the autopilot, the in-memory ports, a
//! simulator's.

use crate::boat::autopilot::MavlinkVessel;
use crate::no_heap::ports::memory::{MemRadio, MemVessel};
use crate::no_heap::ports::{Radio, Vessel};
use crate::no_heap::water::sample::LatLonE7;

/// What the boat's loop asks of a radio beyond the agent's port: its own
/// counters, for the once-a-step line.
pub trait BoatRadio: Radio {
    /// The driver's counters in a few words (empty: it keeps none).
    fn counters(&self) -> String {
        String::new()
    }
}

/// What the boat's loop asks of a vessel beyond the agent's port: time to
/// read and send (an autopilot's link), and the autopilot itself when it
/// is one (its events, the operator's lines, the helm).
pub trait BoatVessel: Vessel {
    /// Reads what arrived and sends what is due, before each poll.
    fn service(&mut self, _now_ms: u64) {}
    /// The MAVLink autopilot behind this vessel, if it is one.
    fn autopilot(&mut self) -> Option<&mut MavlinkVessel> {
        None
    }
    /// The boat's fix in latitude/longitude at `now_ms`, if the vessel
    /// knows one (an autopilot does; a vessel of cells only does not).
    fn fix(&mut self, _now_ms: u64) -> Option<LatLonE7> {
        None
    }
}

impl BoatVessel for MavlinkVessel {
    fn service(&mut self, now_ms: u64) {
        MavlinkVessel::service(self, now_ms);
    }
    fn autopilot(&mut self) -> Option<&mut MavlinkVessel> {
        Some(self)
    }
    fn fix(&mut self, now_ms: u64) -> Option<LatLonE7> {
        self.state.fix(now_ms)
    }
}

impl BoatVessel for MemVessel {}

impl<V: BoatVessel + ?Sized> BoatVessel for &mut V {
    fn service(&mut self, now_ms: u64) {
        V::service(self, now_ms);
    }
    fn autopilot(&mut self) -> Option<&mut MavlinkVessel> {
        V::autopilot(self)
    }
    fn fix(&mut self, now_ms: u64) -> Option<LatLonE7> {
        V::fix(self, now_ms)
    }
}

impl<const N: usize> BoatRadio for MemRadio<N> {
    fn counters(&self) -> String {
        if self.dropped > 0 {
            format!("{} frames dropped (queue full)", self.dropped)
        } else {
            String::new()
        }
    }
}

impl<R: BoatRadio + ?Sized> BoatRadio for &mut R {
    fn counters(&self) -> String {
        R::counters(self)
    }
}
