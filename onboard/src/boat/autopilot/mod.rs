//! The autopilot over MAVLink 2 (ArduPilot Rover, on the Navio2 in the
//! seed's boats): the boat's position, battery and helm behind the agent's
//! [`Vessel`] trait.
//!
//! [`AutopilotState`] is the logic without I/O (which autopilot is ours,
//! is it alive and in GUIDED, where are we, how much charge is left, what
//! to send and when); [`MavlinkVessel`] puts it on a real MAVLink
//! connection (`udpin:`/`udpout:`/`serial:` addresses of the `mavlink`
//! crate). The rules (`docs/deploy.md`):
//!
//! * the autopilot is the first system whose HEARTBEAT says it is one
//!   (or the configured `target_system`); everything from other systems is
//!   counted and ignored;
//! * it is *lost* when no HEARTBEAT came for `lost_after_ms`; it *holds*
//!   when its mode is not GUIDED. Lost or holding, we stop commanding (a
//!   human or a failsafe has the helm) and say so once; when it is back in
//!   GUIDED the current waypoint is sent again at once;
//! * a waypoint is SET_POSITION_TARGET_GLOBAL_INT (position only) at the
//!   centre of the cell, re-sent every `resend_every_ms` while in GUIDED;
//! * a position older than `lost_after_ms` is no fix; a fix outside the
//!   map is no fix (and said once per excursion).

mod settings;
#[cfg(feature = "mavlink")]
mod state;
#[cfg(feature = "mavlink")]
mod vessel;

pub use settings::{AutopilotSettings, ONBOARD_COMPUTER, ROVER_GUIDED};
#[cfg(feature = "mavlink")]
pub use state::{AutopilotEvent, AutopilotState, AutopilotStats, Helm, degrees_e7, position_only};
#[cfg(feature = "mavlink")]
pub use vessel::{MavlinkVessel, SendError};
