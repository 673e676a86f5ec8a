//! The boat's std parts: what a Linux boat (a Raspberry Pi) adds to the
//! [`no_heap`](crate::no_heap).
//!
//! May use: `std`, files, sockets, threads, the heap, and the crates of the
//! features below. May not: define rules the simulator or the no-heap
//! layer must share (those live in `no_heap`), or hold simulator or
//! development code (the simulator plugs its own ports into [`drive`]).
//! Each feature is what a deployment picks:
//!
//! | module | feature | what |
//! | --- | --- | --- |
//! | [`map_file`], [`config`] | `std` | map folders and `boat.toml`, validated |
//! | [`epoch`] | `std` | the boot epoch, durable across reboots and power cuts |
//! | [`golden`] | `std` | golden-vector files (the reference outputs of a model) |
//! | [`event_log`] | `std` | the boat's event log (JSON lines), written and read back |
//! | [`sampling`] | `drive` | when the boat samples (en route, and at each step's cell after the dwell) and the probes' thread |
//! | [`store`] | `std` | the sample store: every sample, CRC'd and synced, kept through power cuts until the shore has it |
//! | [`model`] | `tract` | the exported network under tract |
//! | [`ort_runtime`] | `ort` | ONNX Runtime, the reference runtime of `verify-model` |
//! | [`autopilot`] | `mavlink` | MAVLink 2 to ArduPilot: the boat's [`Vessel`](crate::no_heap::ports::Vessel) |
//! | [`links`] | `std` (the serial modem and the SX126x: `linux-hal`) | UDP, a serial LoRa modem, an SX126x on spidev + GPIO |
//! | [`assemble`] | `drive` | where a boat is put together: `BoatConfig` + map → [`assemble::Boat`] |
//! | [`drive`] | `drive` | where it runs: the one loop on a [`Clock`](crate::no_heap::ports::Clock), the system clock at sea |
//! | [`ports`] | `drive` | what the loop asks of a radio and a vessel beyond the agent's ports |
//! | [`journal`] | `drive` | what a boat logs: text lines, the event log, the operator's STATUSTEXT |
//! | [`command_line`] | `command-line` | every binary's flags refused in one line, exit 2 |
//! | [`error`] | `std` | why a boat could not be assembled or run |

#[cfg(feature = "drive")]
pub mod assemble;
pub mod autopilot;
#[cfg(feature = "command-line")]
pub mod command_line;
pub mod config;
#[cfg(feature = "drive")]
pub mod drive;
pub mod epoch;
pub mod error;
pub mod event_log;
pub mod golden;
#[cfg(feature = "drive")]
pub mod journal;
pub mod links;
pub mod map_file;
#[cfg(feature = "tract")]
pub mod model;
#[cfg(feature = "ort")]
pub mod ort_runtime;
#[cfg(feature = "drive")]
pub mod ports;
#[cfg(feature = "drive")]
pub mod sampling;
pub mod store;
mod toml_input;

/// The agent as a boat runs it: the network under tract (or its fallback),
/// a heap scratch buffer, a shared map.
#[cfg(feature = "tract")]
pub type BoatAgent = crate::no_heap::agent::Agent<
    model::TractPolicy,
    Vec<f32>,
    std::sync::Arc<crate::no_heap::world::Map>,
>;
