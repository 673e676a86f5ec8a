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
//! * our autopilot is the first autopilot of system `target_system` (else
//!   our own `system_id`: a companion computer shares its vehicle's) to
//!   send a HEARTBEAT, never another while the boat runs; other systems'
//!   autopilots (another boat's, forwarded) are said once and ignored;
//! * it is *lost* when no HEARTBEAT came for `lost_after_ms`; it *holds*
//!   when its mode is not GUIDED, or it is disarmed. Lost or holding, we
//!   stop commanding (a human or a failsafe has the helm) and say so once;
//!   GUIDED and armed counts once two HEARTBEATs in a row say it, and then
//!   the current waypoint is sent again at once;
//! * a waypoint is SET_POSITION_TARGET_GLOBAL_INT (position only) at the
//!   centre of the cell, re-sent every `resend_every_ms` while in GUIDED;
//!   ArduPilot reports what it steers to (POSITION_TARGET_GLOBAL_INT), and
//!   a waypoint not echoed within `confirm_within_ms` is said, with the
//!   likely reason (the system id);
//! * a position older than `lost_after_ms`, at 0°, 0°, without a 3D GPS
//!   fix (GPS_RAW_INT), or outside the map is no fix (said once);
//! * the charge never rises while the boat runs (`ChargeSource`);
//! * the operator's lines go as STATUSTEXT (`operator`), rate-limited.

#[cfg(feature = "mavlink")]
pub mod ardupilot;
#[cfg(feature = "mavlink")]
pub mod operator;
mod settings;
#[cfg(feature = "mavlink")]
mod state;
#[cfg(feature = "mavlink")]
mod vessel;

pub use settings::{AutopilotSettings, ChargeSource, ONBOARD_COMPUTER, ROVER_GUIDED};
#[cfg(feature = "mavlink")]
pub use state::{
    AutopilotEvent, AutopilotState, AutopilotStats, Helm, SETTLE_HEARTBEATS, degrees_e7,
    position_only,
};
#[cfg(feature = "mavlink")]
pub use vessel::{ConnectError, MavlinkVessel, SendError};
