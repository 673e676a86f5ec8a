//! `onboard run --config boat.toml`: the boat assembled from its config
//! (`onboard::boat::assemble`), its ports opened — the radio of `[link]`
//! (`udp`, `uart-modem`, `sx126x`), the autopilot of `[autopilot]` over
//! MAVLink, the system clock — and driven until the mission ends
//! (`onboard::boat::drive`).

use std::path::Path;
use std::sync::Arc;

use onboard::boat::assemble::{Boat, BoatRadio, Models, assemble};
use onboard::boat::autopilot::{AutopilotState, MavlinkVessel};
use onboard::boat::config::{self as boat_config, BoatConfig, LinkToml};
use onboard::boat::drive::{SystemClock, drive};
use onboard::boat::error::BoatError;
use onboard::boat::links;
use onboard::boat::map_file;
use onboard::no_heap::world::Map;

pub fn run(config: &Path) -> Result<(), BoatError> {
    let cfg = boat_config::load(config).map_err(BoatError::Config)?;
    let file = map_file::load(&cfg.map)?;
    let geo = boat_config::geo_frame(&cfg, file.geo, f64::from(file.map.cell_size_m()))
        .map_err(BoatError::Config)?;
    let map: Arc<Map> = Arc::from(file.map);
    let link = cfg
        .link
        .as_ref()
        .ok_or_else(|| BoatError::Config("link: missing; a boat needs its radio (a [link] table: kind = \"udp\", \"uart-modem\" or \"sx126x\")".into()))?;
    // The autopilot first: a wrong endpoint or a map not on Earth is a
    // configuration error, before the model is even loaded.
    let autopilot = cfg.autopilot.as_ref().ok_or_else(|| {
        BoatError::Config("autopilot: a boat on a real link needs its autopilot (an [autopilot] table with endpoint)".into())
    })?;
    let frame = geo.ok_or_else(|| BoatError::Config(
        "geo: the autopilot speaks latitude/longitude; put the map on Earth with [geo] origin = [lat, lon] in boat.toml or map.toml".into(),
    ))?;
    let state = AutopilotState::new(autopilot.settings, frame, map.rows(), map.cols());
    let mut vessel = MavlinkVessel::connect(&autopilot.endpoint, state).map_err(BoatError::Link)?;
    let mut boat = assemble(&cfg, map, &mut Models::default())?;
    let settings = || {
        cfg.radio
            .ok_or_else(|| BoatError::Config("radio: missing".into()))
    };
    match link {
        LinkToml::Udp { bind, peers } => {
            let radio = links::UdpRadio::open(bind, peers).map_err(BoatError::Link)?;
            fly(&cfg, &mut boat, radio, &mut vessel)
        }
        LinkToml::UartModem { device, baud } => {
            let radio =
                links::open_uart_modem(device, *baud, &settings()?).map_err(BoatError::Link)?;
            fly(&cfg, &mut boat, radio, &mut vessel)
        }
        LinkToml::Sx126x {
            spi,
            gpio_chip,
            busy_line,
            dio1_line,
            reset_line,
        } => {
            let radio = links::open_sx126x(
                spi,
                gpio_chip,
                [*busy_line, *dio1_line, *reset_line],
                settings()?,
            )
            .map_err(BoatError::Link)?;
            fly(&cfg, &mut boat, radio, &mut vessel)
        }
    }
}

/// The boat on its open radio and autopilot, on the system clock, until
/// the mission ends (refused at once if it already has).
fn fly(
    cfg: &BoatConfig,
    boat: &mut Boat,
    mut radio: impl BoatRadio,
    vessel: &mut MavlinkVessel,
) -> Result<(), BoatError> {
    let mut clock = SystemClock::for_mission(cfg)?;
    let Ok(()) = drive(boat, &mut clock, &mut radio, vessel);
    Ok(())
}
