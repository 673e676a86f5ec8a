//! The lake world of the seed paper, written once: the map, the visit
//! bookkeeping, the observation image, the reward pieces and the step
//! rules. The simulator, the trainer (through the simulator) and the boat
//! (its planner) all call these.

pub mod geo;
pub mod map;
pub mod observation;
pub mod path;
pub mod reward;
pub mod step;
pub mod visits;

pub use map::{Map, MapError};
pub use observation::{BoatMark, ObservationEncoding, View};
pub use visits::VisitState;
