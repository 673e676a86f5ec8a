//! The policy interface of the core: Q-values for every boat from an
//! observation buffer. Implementations: the tract-run network (`std`
//! feature, `crate::boat::model`) and ONNX Runtime (`ort` feature,
//! `crate::boat::ort_runtime`); the core's fallbacks (`crate::no_heap::baseline`)
//! choose moves without Q-values and are not policies.

/// Q-values per action, in action order (`protocol::Move::ACTIONS`).
pub type QRow = [f32; 8];

/// A policy that scores every boat's 8 moves from one observation.
///
/// Shaped like embedded-hal traits: an associated error type, `&mut self`
/// so an implementation may reuse its buffers between calls.
pub trait Policy {
    type Error: core::fmt::Debug + core::fmt::Display;

    /// Boats this policy commands (rows of [`Policy::q_values`]).
    fn agents(&self) -> usize;

    /// Length of the observation buffer it expects (`[C, H, W]` for the
    /// shared layout, `[agents, C, H, W]` for the per-boat one).
    fn observation_len(&self) -> usize;

    /// Writes one [`QRow`] per boat into `q` (`q.len() == agents()`).
    fn q_values(&mut self, observation: &[f32], q: &mut [QRow]) -> Result<(), Self::Error>;
}

impl<P: Policy + ?Sized> Policy for &mut P {
    type Error = P::Error;

    fn agents(&self) -> usize {
        (**self).agents()
    }

    fn observation_len(&self) -> usize {
        (**self).observation_len()
    }

    fn q_values(&mut self, observation: &[f32], q: &mut [QRow]) -> Result<(), Self::Error> {
        (**self).q_values(observation, q)
    }
}
