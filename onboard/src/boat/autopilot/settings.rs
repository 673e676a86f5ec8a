//! How the boat talks to its autopilot (`[autopilot]` of `boat.toml`),
//! without MAVLink itself: what a config can say before any link is open.

/// ArduPilot Rover's GUIDED mode (HEARTBEAT `custom_mode`).
pub const ROVER_GUIDED: u32 = 15;
/// MAV_COMP_ID_ONBOARD_COMPUTER: what we are on the autopilot's bus.
pub const ONBOARD_COMPUTER: u8 = 191;

/// How we talk to the autopilot (`[autopilot]` of `boat.toml`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AutopilotSettings {
    /// Our MAVLink system id (a companion computer shares its vehicle's).
    pub system_id: u8,
    pub component_id: u8,
    /// Only this system is our autopilot (`None`: the first one heard).
    pub target_system: Option<u8>,
    /// The `custom_mode` in which the autopilot follows our waypoints.
    pub guided_mode: u32,
    /// No HEARTBEAT (or position) for this long: lost.
    pub lost_after_ms: u64,
    pub heartbeat_every_ms: u64,
    /// The current waypoint is sent again this often while in GUIDED.
    pub resend_every_ms: u64,
    /// The tolerance band at cell borders (GNSS noise does not flip cells).
    pub border_band_m: f64,
    /// Steps a full battery lasts, for the charge estimate when the
    /// autopilot reports no `time_remaining`.
    pub full_battery_steps: u32,
    /// The mission's step, to turn `time_remaining` into steps.
    pub step_ms: u64,
    /// A waypoint the autopilot has not echoed (POSITION_TARGET_GLOBAL_INT)
    /// this long after it was first sent in GUIDED is not being taken;
    /// 0 turns the check off (an autopilot that reports no target).
    pub confirm_within_ms: u64,
    /// Where the boat's belief of its charge comes from.
    pub charge: ChargeSource,
}

/// Where the boat's belief of its charge comes from (`docs/deploy.md`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChargeSource {
    /// The autopilot's percentage (BATTERY_STATUS, else SYS_STATUS), and
    /// its `time_remaining` when it reports one. A smart battery (SMBus,
    /// DroneCAN) measures its own charge; an analog monitor counts the
    /// current consumed since the autopilot booted, so it reads 100 % after
    /// every reboot.
    Autopilot,
    /// The pack voltage (SYS_STATUS `voltage_battery`), linear per cell
    /// from `empty_mv` (0 %) to `full_mv` (100 %): true after a reboot,
    /// but it sags under load.
    Voltage {
        cells: u8,
        empty_mv: u16,
        full_mv: u16,
    },
}

impl Default for AutopilotSettings {
    fn default() -> AutopilotSettings {
        AutopilotSettings {
            system_id: 1,
            component_id: ONBOARD_COMPUTER,
            target_system: None,
            guided_mode: ROVER_GUIDED,
            lost_after_ms: 3_000,
            heartbeat_every_ms: 1_000,
            resend_every_ms: 5_000,
            border_band_m: 20.0,
            full_battery_steps: 30,
            step_ms: 900_000,
            confirm_within_ms: 5_000,
            charge: ChargeSource::Autopilot,
        }
    }
}
