//! `onboard run --config boat.toml`: the boat assembled from its config
//! (`onboard::boat::assemble`), its ports opened — the radio of `[link]`
//! (`udp`, `uart-modem`, `sx126x`), the autopilot of `[autopilot]` over
//! MAVLink, the system clock — and driven until the mission ends
//! (`onboard::boat::drive`).

use std::path::Path;

use onboard::boat::assemble::{Boat, BoatRadio, Models, assemble, load_map, open_autopilot};
use onboard::boat::autopilot::MavlinkVessel;
use onboard::boat::config::{self as boat_config, BoatConfig, LinkToml, ProbesSetup};
use onboard::boat::drive::{SystemClock, drive};
use onboard::boat::error::BoatError;
use onboard::boat::links;

/// The probes of `[probes]` fitted to the boat's sampler.
#[cfg(feature = "linux-hal")]
fn fit_probes(boat: &mut Boat, probes: &ProbesSetup) -> Result<(), BoatError> {
    let thread = onboard::boat::sampling::open_probes(probes)?;
    boat.set_probes(Box::new(thread));
    Ok(())
}

/// A build without the Linux drivers has no I2C bus.
#[cfg(not(feature = "linux-hal"))]
fn fit_probes(_boat: &mut Boat, probes: &ProbesSetup) -> Result<(), BoatError> {
    Err(BoatError::Probes {
        bus: probes.bus.clone(),
        reason: "this onboard was built without the Linux drivers (feature linux-hal): no I2C"
            .into(),
    })
}

pub fn run(config: &Path) -> Result<(), BoatError> {
    let cfg = boat_config::load(config)?;
    let (map, geo) = load_map(&cfg)?;
    let link = cfg.link.as_ref().ok_or_else(|| BoatError::Missing {
        key: "link",
        expected: "missing; a boat needs its radio (a [link] table: kind = \"udp\", \"uart-modem\" or \"sx126x\")".into(),
    })?;
    // The autopilot first: a wrong endpoint or a map not on Earth is a
    // configuration error, before the model is even loaded.
    let mut vessel = open_autopilot(&cfg, &map, geo)?.ok_or_else(|| BoatError::Missing {
        key: "autopilot",
        expected: "a boat on a real link needs its autopilot (an [autopilot] table with endpoint)"
            .into(),
    })?;
    let mut boat = assemble(&cfg, map, &mut Models::default())?;
    if let Some(probes) = &cfg.probes {
        fit_probes(&mut boat, probes)?;
    }
    // The config refuses a real radio without [radio]; never missing here.
    #[cfg(feature = "linux-hal")]
    let settings = || {
        cfg.radio.ok_or_else(|| BoatError::Missing {
            key: "radio",
            expected: "missing".into(),
        })
    };
    match link {
        LinkToml::Udp { bind, peers } => {
            let radio = links::UdpRadio::open(bind, peers)?;
            fly(&cfg, &mut boat, radio, &mut vessel)
        }
        #[cfg(feature = "linux-hal")]
        LinkToml::UartModem { device, baud } => {
            let radio = links::open_uart_modem(device, *baud, &settings()?)?;
            fly(&cfg, &mut boat, radio, &mut vessel)
        }
        #[cfg(feature = "linux-hal")]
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
            )?;
            fly(&cfg, &mut boat, radio, &mut vessel)
        }
        #[cfg(not(feature = "linux-hal"))]
        LinkToml::UartModem { .. } | LinkToml::Sx126x { .. } => Err(BoatError::Missing {
            key: "link.kind",
            expected: "this onboard was built without the Linux radio drivers (feature linux-hal): only kind = \"udp\" links; build with the default features for a LoRa radio".into(),
        }),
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
