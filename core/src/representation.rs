//! What the paper calls a *representation* (§3.1): a way of turning an object view into a
//! feature vector of fixed length. Each representation feeds its own instance-based learner
//! ([`crate::learning::learner::Learner`]), and the learners vote (§3.2).
//!
//! The core's representations are the four handcrafted global descriptors of
//! [`crate::descriptor`] ([`Good`](crate::descriptor::good::Good),
//! [`Esf`](crate::descriptor::esf::Esf), [`Vfh`](crate::descriptor::vfh::Vfh),
//! [`Grsd`](crate::descriptor::grsd::Grsd)); a host adds its own through the same trait (the
//! `lense` crate's CNN embedding of orthographic views, with its own error type).

use crate::Error;

/// Turns an object view of type `V` into a feature vector of fixed dimension.
pub trait Representation<V: ?Sized> {
    /// Why a view could not be described. The core's representations use [`Error`]; a host
    /// representation may carry more (a model's inference error), as long as every core
    /// error converts into it.
    type Error: From<Error>;
    /// The representation's specification, stored in saved states so a memory is never
    /// loaded into another representation: a short lower-case name (`good`, `esf`, `vfh`,
    /// `grsd`) for the core's, possibly with parameters on a host.
    fn name(&self) -> &str;
    /// Length of the feature vector.
    fn dim(&self) -> usize;
    /// Writes the features of `view` into `out` (length [`Representation::dim`]).
    fn describe(&mut self, view: &V, out: &mut [f32]) -> Result<(), Self::Error>;
}
