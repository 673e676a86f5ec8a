//! The shore side of a fleet: what a crew runs on a laptop by the lake.
//! [`lake_import`] makes a map folder from a GIS outline; [`review`] draws
//! a mission from its boats' event logs; [`plot`] draws a mission's
//! pictures (the simulator draws its missions with it too); [`maps`] finds
//! a map folder by name; [`samples`] keeps the fleet's water samples (a
//! boat's store synced at the dock) behind one narrow database interface,
//! and [`exports`] writes them as `samples.csv` and `samples.geojson`. The
//! station that receives the boats' samples over the radio and sends them
//! commands will live here as well.
//!
//! May use: `std`, files, an embedded database, the boat's std library
//! (`onboard::boat`: map folders, event logs, the sample store's format) and its no-heap rules (replaying a mission's
//! reward). May not: simulate (the ground truth is `firmware_sim`'s) or
//! hold a rule of the lake of its own.

pub mod error;
pub use error::ShoreError;
pub mod estimate;
pub mod exports;
pub mod lake_import;
pub mod maps;
pub mod plot;
pub mod review;
pub mod samples;
pub mod survey;
