//! An instance-based learner (paper §3.2): one representation, its instance memory, a
//! distance function and k. The agent drives learners through the object-safe [`Member`]
//! trait, so one ensemble can mix fixed-capacity and host memories and any representation.

use super::{
    knn::{self, Answer, KnnParams},
    labels::CategoryId,
    memory::{EvictionPolicy, Storage},
    unknown::Calibration,
};
use crate::{Error, representation::Representation};

/// What the agent needs of an ensemble member; implemented by [`Learner`].
pub trait Member<V: ?Sized> {
    /// Why a view could not be described: the representation's error type.
    type Error: From<Error>;
    /// The representation's name.
    fn name(&self) -> &str;
    /// Computes the features of `view` into the learner's query buffer.
    fn describe(&mut self, view: &V) -> Result<(), Self::Error>;
    /// Stores the features last computed by [`Member::describe`] under `label`; with
    /// `ask_first`, first recognises them and counts whether that was right (the prequential
    /// accuracy, [`Calibration::record_answer`]).
    fn store_described(&mut self, label: CategoryId, ask_first: bool) -> Result<(), Error>;
    /// Recognises the features last computed by [`Member::describe`].
    fn answer_described(&self) -> Result<Answer, Error>;
    /// What the learner has seen of its memory (unknown threshold, prequential accuracy).
    fn calibration(&self) -> &Calibration;
    /// The calibration, mutable (loading a saved state, rolling back a failed teach).
    fn calibration_mut(&mut self) -> &mut Calibration;
    /// Rebuilds the calibration's distance summaries from the memory when they are stale
    /// ([`Calibration::is_stale`]) or `force` is set. O(n²) distances.
    fn recalibrate(&mut self, force: bool);
    /// The instance memory.
    fn storage(&self) -> &dyn Storage;
    /// The instance memory, mutable (forgetting, loading, rolling back).
    fn storage_mut(&mut self) -> &mut dyn Storage;
    /// The k-NN settings.
    fn knn(&self) -> &KnnParams;
    /// The k-NN settings, mutable (e.g. when loading a saved state).
    fn knn_mut(&mut self) -> &mut KnnParams;
    /// What happens when the memory is full.
    fn eviction(&self) -> EvictionPolicy;
    /// Changes what happens when the memory is full.
    fn set_eviction(&mut self, policy: EvictionPolicy);
}

/// A learner over representation `R`, memory `S` and a query buffer `B`
/// (`[f32; D]` on firmware, `Vec<f32>` on a host), of length `R::dim()`.
#[derive(Debug, Clone)]
pub struct Learner<R, S, B> {
    /// The representation.
    pub representation: R,
    /// The instance memory.
    pub memory: S,
    /// k, distance function and unknown threshold.
    pub params: KnnParams,
    /// What happens when the memory is full.
    pub eviction: EvictionPolicy,
    /// What the learner has seen of its memory ([`crate::learning::unknown`]).
    pub calibration: Calibration,
    query: B,
}

impl<R, S: Storage, B: AsRef<[f32]> + AsMut<[f32]>> Learner<R, S, B> {
    /// A learner; `query` must have the memory's dimension.
    pub fn new(representation: R, memory: S, params: KnnParams, query: B) -> Result<Self, Error> {
        let got = query.as_ref().len();
        if got != memory.dim() {
            return Err(Error::DimensionMismatch {
                expected: memory.dim(),
                got,
            });
        }
        Ok(Learner {
            representation,
            memory,
            params,
            eviction: EvictionPolicy::Never,
            calibration: Calibration::new(),
            query,
        })
    }
}

impl<V: ?Sized, R, S, B> Member<V> for Learner<R, S, B>
where
    R: Representation<V>,
    S: Storage,
    B: AsRef<[f32]> + AsMut<[f32]>,
{
    type Error = R::Error;
    fn name(&self) -> &str {
        self.representation.name()
    }
    fn describe(&mut self, view: &V) -> Result<(), R::Error> {
        self.representation.describe(view, self.query.as_mut())
    }
    fn store_described(&mut self, label: CategoryId, ask_first: bool) -> Result<(), Error> {
        let query = self.query.as_ref();
        let answer = if ask_first {
            // Invalid k is reported when asking; the view is still stored.
            let len = self.memory.len();
            knn::classify_first(&self.memory, len, query, &self.params, None)
                .ok()
                .and_then(|a| a.candidate)
        } else {
            None
        };
        self.eviction.push(&mut self.memory, label, query)?;
        if ask_first {
            self.calibration.record_answer(answer, label);
        }
        Ok(())
    }
    fn answer_described(&self) -> Result<Answer, Error> {
        knn::classify(
            &self.memory,
            self.query.as_ref(),
            &self.params,
            &self.calibration,
        )
    }
    fn calibration(&self) -> &Calibration {
        &self.calibration
    }
    fn calibration_mut(&mut self) -> &mut Calibration {
        &mut self.calibration
    }
    fn recalibrate(&mut self, force: bool) {
        if force || self.calibration.is_stale(self.memory.len()) {
            self.calibration.rebuild(&self.memory, self.params.distance);
        }
    }
    fn storage(&self) -> &dyn Storage {
        &self.memory
    }
    fn storage_mut(&mut self) -> &mut dyn Storage {
        &mut self.memory
    }
    fn knn(&self) -> &KnnParams {
        &self.params
    }
    fn knn_mut(&mut self) -> &mut KnnParams {
        &mut self.params
    }
    fn eviction(&self) -> EvictionPolicy {
        self.eviction
    }
    fn set_eviction(&mut self, policy: EvictionPolicy) {
        self.eviction = policy;
    }
}
