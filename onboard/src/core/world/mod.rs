//! The lake world of the seed paper, written once: the map, the visit
//! bookkeeping, the observation image and the reward pieces. The simulator,
//! the trainer (through the simulator) and the boat all call these.

pub mod geo;
pub mod map;
pub mod observation;
pub mod path;
pub mod reward;
pub mod visits;

pub use map::{Map, MapError};
pub use observation::{BoatMark, ObservationEncoding, View};
pub use visits::VisitState;
