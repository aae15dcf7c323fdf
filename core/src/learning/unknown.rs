//! Unknown objects (paper §3.2: "if the dissimilarity to the nearest stored instance exceeds a
//! threshold the object is *unknown*"; `../shared/spec/protocol.md` §3.4: the public code never
//! applies it and the paper gives no value). Each learner calibrates its own threshold from
//! its memory, with no extra data and no calibration phase, as a lifelong learner must.
//!
//! **Calibration.** Leave-one-out over the learner's own memory: for every stored instance,
//! the distance to the nearest *other* instance of its category (`within`: what a view of a
//! known category looks like to the memory) and to the nearest instance of any other
//! category (`across`: what a view of a category the memory does not have looks like, since
//! to the rest of the memory the instance's category is unknown). Each is summarised by the
//! mean and standard deviation of `ln(d − d₀)`, where `d₀` is the distance function's value
//! for identical vectors ([`Distance::floor`]). The summaries are rebuilt as the memory
//! grows — every time while it holds fewer than [`RECALIBRATE_BELOW`] instances, then each
//! time it has grown by a quarter ([`Calibration::is_stale`]) — so a lifelong learner has no
//! calibration phase and the cost stays O(n²) amortised over n teaches.
//!
//! (Distances seen when each view was taught would be cheaper but are biased: an early view
//! meets a memory of few categories, so its nearest other category is farther than an
//! unknown object's is later; measured on the restaurant set, that put the threshold about
//! twice too far.)
//!
//! The learner also counts, for every view taught, whether it recognised the view before
//! storing it (its prequential accuracy, used by [`super::ensemble::Fusion::Accuracy`]).
//!
//! **Threshold.** In log space, midway between the two means, `x = (μw + μa) / 2`, then
//! `t = d₀ + eˣ`: where two normal densities of equal (pooled) variance cross, the
//! geometric mean of the typical within- and across-category distances. A view whose
//! nearest neighbour is farther than `t` is unknown to that learner. Until both summaries
//! have two samples, or when the categories do not separate (`μa ≤ μw`), there is no
//! threshold and the learner never answers unknown. (The point of equal standard scores,
//! `(μw·σa + μa·σw) / (σw + σa)`, was tried first: the across distances of a small memory
//! are tightly spread, which pulled it close to the across mean and let most unknown views
//! through on the restaurant set.)
//!
//! **Separation.** `(μa − μw) / σ²` with the pooled variance `σ² = (σw² + σa²) / 2`: the
//! weight of the learner's log distance in a naive-Bayes combination of the members'
//! likelihood ratios ([`super::ensemble::Fusion::Distance`]).
//!
//! The state is a few numbers per learner (no heap), saved with the memory.

use crate::learning::{distance::Distance, labels::CategoryId, memory::Storage};
use serde::{Deserialize, Serialize};

/// How a learner decides that a view is unknown.
///
/// The variant order is part of the saved format: `Off` and `Fixed` encode exactly as the
/// first format's `Option<f32>` (`None`, `Some`), so version-1 memories read unchanged.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub enum UnknownThreshold {
    /// Never unknown while the memory holds anything (the paper's evaluation protocols).
    #[default]
    Off,
    /// Unknown when the nearest instance is farther than this distance.
    Fixed(f32),
    /// Unknown when the nearest instance is farther than the calibrated threshold
    /// ([`Calibration::threshold`]).
    Auto,
}

impl UnknownThreshold {
    /// The threshold in force given the learner's calibration (`None`: never unknown).
    pub fn resolve(self, calibration: &Calibration, distance: Distance) -> Option<f32> {
        match self {
            UnknownThreshold::Off => None,
            UnknownThreshold::Fixed(t) => Some(t),
            UnknownThreshold::Auto => calibration.threshold(distance),
        }
    }
}

/// Smallest offset from the distance floor that is taken into the logarithm (identical
/// views would otherwise give ln 0).
pub const MIN_OFFSET: f32 = 1e-6;

/// Running mean and variance (Welford) of `ln(max(d − d₀, MIN_OFFSET))`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct LogSummary {
    /// Number of samples.
    pub count: u32,
    /// Mean of the log offsets.
    pub mean: f32,
    /// Sum of squared deviations from the mean.
    pub m2: f32,
}

impl LogSummary {
    /// Adds the distance `d` of a function whose identical-vector value is `floor`.
    pub fn add(&mut self, d: f32, floor: f32) {
        if !d.is_finite() {
            return;
        }
        let x = libm::logf((d - floor).max(MIN_OFFSET));
        self.count = self.count.saturating_add(1);
        let delta = x - self.mean;
        self.mean += delta / self.count as f32;
        self.m2 += delta * (x - self.mean);
    }

    /// The sample standard deviation (0 with fewer than two samples).
    pub fn std_dev(&self) -> f32 {
        if self.count < 2 {
            return 0.0;
        }
        libm::sqrtf((self.m2 / (self.count - 1) as f32).max(0.0))
    }
}

/// A memory smaller than this is recalibrated at every teach.
pub const RECALIBRATE_BELOW: usize = 64;

/// What a learner has seen of its own memory: the distance summaries and its prequential
/// accuracy (module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Calibration {
    /// Leave-one-out nearest same-category distances (instances whose category has others).
    pub within: LogSummary,
    /// Leave-one-out nearest other-category distances (when other categories exist).
    pub across: LogSummary,
    /// Instances in the memory when the summaries were last rebuilt.
    pub instances: u32,
    /// Taught views the learner was asked about before storing them (memory not empty).
    pub asked: u32,
    /// Of those, how many it recognised as their true category.
    pub right: u32,
}

impl Calibration {
    /// Nothing seen yet.
    pub const fn new() -> Self {
        Calibration {
            within: LogSummary {
                count: 0,
                mean: 0.0,
                m2: 0.0,
            },
            across: LogSummary {
                count: 0,
                mean: 0.0,
                m2: 0.0,
            },
            instances: 0,
            asked: 0,
            right: 0,
        }
    }

    /// The calibrated threshold for `distance` (module documentation), `None` while there is
    /// not enough evidence or the categories do not separate.
    pub fn threshold(&self, distance: Distance) -> Option<f32> {
        let (w, a) = (&self.within, &self.across);
        if w.count < 2 || a.count < 2 || a.mean <= w.mean {
            return None;
        }
        let t = distance.floor() + libm::expf(0.5 * (w.mean + a.mean));
        t.is_finite().then_some(t)
    }

    /// How well the learner's distances tell its categories apart, `(μa − μw) / σ²` (module
    /// documentation); `None` without a threshold or without spread.
    pub fn separation(&self) -> Option<f32> {
        let (w, a) = (&self.within, &self.across);
        if w.count < 2 || a.count < 2 || a.mean <= w.mean {
            return None;
        }
        let (sw, sa) = (w.std_dev(), a.std_dev());
        let pooled = 0.5 * (sw * sw + sa * sa);
        (pooled > 0.0).then(|| (a.mean - w.mean) / pooled)
    }

    /// Prequential accuracy with one imaginary right and one wrong answer (Laplace), so a
    /// learner never asked scores 0.5.
    pub fn accuracy(&self) -> f32 {
        (self.right as f32 + 1.0) / (self.asked as f32 + 2.0)
    }

    /// True when the summaries no longer describe a memory of `len` instances: it is small
    /// ([`RECALIBRATE_BELOW`]), shrank, or grew by a quarter since they were rebuilt.
    pub fn is_stale(&self, len: usize) -> bool {
        let last = self.instances as usize;
        len < RECALIBRATE_BELOW || len < last || len.saturating_mul(4) >= last.saturating_mul(5)
    }

    /// Rebuilds the summaries by leave-one-out over every instance of `memory` (module
    /// documentation); keeps the answer counts. O(n²) distances.
    pub fn rebuild<S: Storage + ?Sized>(&mut self, memory: &S, distance: Distance) {
        let floor = distance.floor();
        let (mut within, mut across) = (LogSummary::default(), LogSummary::default());
        for i in 0..memory.len() {
            let Some((label, query)) = memory.instance(i) else {
                continue;
            };
            let mut same = f32::INFINITY;
            let mut other = f32::INFINITY;
            for j in (0..memory.len()).filter(|&j| j != i) {
                let Some((l, features)) = memory.instance(j) else {
                    continue;
                };
                let d = distance.between(query, features);
                let nearest = if l == label { &mut same } else { &mut other };
                if d < *nearest {
                    *nearest = d;
                }
            }
            if same.is_finite() {
                within.add(same, floor);
            }
            if other.is_finite() {
                across.add(other, floor);
            }
        }
        self.within = within;
        self.across = across;
        self.instances = u32::try_from(memory.len()).unwrap_or(u32::MAX);
    }

    /// Counts one taught view the learner was asked about before storing it: `answer` its
    /// label for it, `label` the truth.
    pub fn record_answer(&mut self, answer: Option<CategoryId>, label: CategoryId) {
        if answer.is_none() {
            return; // an empty memory was not asked
        }
        self.asked = self.asked.saturating_add(1);
        if answer == Some(label) {
            self.right = self.right.saturating_add(1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learning::memory::FixedMemory;

    #[test]
    fn log_summary_matches_hand_computed_moments() {
        // ln offsets of 1, e, e²: 0, 1, 2 → mean 1, sample variance 1.
        let mut s = LogSummary::default();
        for d in [
            1.0,
            core::f32::consts::E,
            core::f32::consts::E * core::f32::consts::E,
        ] {
            s.add(d, 0.0);
        }
        assert_eq!(s.count, 3);
        assert!((s.mean - 1.0).abs() < 1e-5);
        assert!((s.std_dev() - 1.0).abs() < 1e-5);
        // The floor is subtracted: Motyka's 0.5 + e^0 → ln 1 = 0.
        let mut m = LogSummary::default();
        m.add(1.5, 0.5);
        assert!(m.mean.abs() < 1e-6);
        // Identical views are clamped, non-finite distances ignored.
        m.add(0.5, 0.5);
        assert!((m.mean - 0.5 * libm::logf(MIN_OFFSET)).abs() < 1e-3);
        m.add(f32::NAN, 0.5);
        assert_eq!(m.count, 2);
    }

    fn summary(xs: &[f32]) -> LogSummary {
        let mut s = LogSummary::default();
        for &x in xs {
            s.add(libm::expf(x), 0.0);
        }
        s
    }

    #[test]
    fn threshold_is_midway_between_the_log_means_and_separation_is_pooled() {
        // within: ln d ∈ {−3, −1} → μ −2, σ² 2; across: {−1.5, −0.5} → μ −1, σ² ½.
        // x = (−2 − 1) / 2 = −1.5; separation (−1 + 2) / ((2 + ½) / 2) = 0.8.
        let c = Calibration {
            within: summary(&[-3.0, -1.0]),
            across: summary(&[-1.5, -0.5]),
            ..Calibration::new()
        };
        let t = c.threshold(Distance::Euclidean).unwrap();
        assert!((t - libm::expf(-1.5)).abs() < 1e-5, "{t}");
        assert!((c.separation().unwrap() - 0.8).abs() < 1e-5);
        // Motyka adds its floor 0.5.
        let m = c.threshold(Distance::Motyka).unwrap();
        assert!((m - 0.5 - libm::expf(-1.5)).abs() < 1e-5);
        // No spread at all: a threshold, but no separation weight.
        let z = Calibration {
            within: summary(&[-2.0, -2.0]),
            across: summary(&[0.0, 0.0]),
            ..Calibration::new()
        };
        assert!((z.threshold(Distance::Euclidean).unwrap() - libm::expf(-1.0)).abs() < 1e-5);
        assert_eq!(z.separation(), None);
    }

    #[test]
    fn no_threshold_without_evidence_or_separation() {
        assert_eq!(Calibration::new().threshold(Distance::Euclidean), None);
        let one = Calibration {
            within: summary(&[-3.0]),
            across: summary(&[0.0, 1.0]),
            ..Calibration::new()
        };
        assert_eq!(one.threshold(Distance::Euclidean), None);
        let inverted = Calibration {
            within: summary(&[0.0, 1.0]),
            across: summary(&[-1.0, 0.0]),
            ..Calibration::new()
        };
        assert_eq!(inverted.threshold(Distance::Euclidean), None);
    }

    #[test]
    fn leave_one_out_records_nearest_distances() {
        let (a, b) = (CategoryId(0), CategoryId(1));
        let mut m: FixedMemory<4, 1> = FixedMemory::new();
        m.push(a, &[0.0]).unwrap();
        m.push(a, &[1.0]).unwrap();
        m.push(b, &[4.0]).unwrap();
        m.push(b, &[10.0]).unwrap();
        let mut c = Calibration::new();
        c.rebuild(&m, Distance::Manhattan);
        // within: 0 → 1, 1 → 1 (a); 4 → 6, 10 → 6 (b): ln 1, ln 1, ln 6, ln 6.
        // across: 0 → 4, 1 → 3, 4 → 3, 10 → 9.
        let mean = |xs: &[f32]| xs.iter().map(|&x| libm::logf(x)).sum::<f32>() / 4.0;
        assert_eq!((c.within.count, c.across.count, c.instances), (4, 4, 4));
        assert!((c.within.mean - mean(&[1.0, 1.0, 6.0, 6.0])).abs() < 1e-5);
        assert!((c.across.mean - mean(&[4.0, 3.0, 3.0, 9.0])).abs() < 1e-5);
        // A category of one instance has no within sample; one category, no across.
        let mut one: FixedMemory<4, 1> = FixedMemory::new();
        one.push(a, &[0.0]).unwrap();
        one.push(b, &[2.0]).unwrap();
        one.push(b, &[3.0]).unwrap();
        c.rebuild(&one, Distance::Manhattan);
        assert_eq!((c.within.count, c.across.count), (2, 3));
    }

    #[test]
    fn answers_are_counted_and_staleness_follows_growth() {
        let (a, b) = (CategoryId(0), CategoryId(1));
        let mut c = Calibration::new();
        c.record_answer(Some(a), a);
        c.record_answer(Some(b), a);
        c.record_answer(None, a); // an empty memory: not asked
        assert_eq!((c.asked, c.right), (2, 1));
        assert!((c.accuracy() - 0.5).abs() < 1e-6); // (1 + 1) / (2 + 2)
        c.instances = 100;
        assert!(c.is_stale(10), "small memories always");
        assert!(c.is_stale(99), "shrunk");
        assert!(!c.is_stale(100) && !c.is_stale(124));
        assert!(c.is_stale(125), "grown by a quarter");
    }

    #[test]
    fn resolve_follows_the_mode() {
        let c = Calibration {
            within: summary(&[-3.0, -1.0]),
            across: summary(&[0.0, 2.0]),
            ..Calibration::new()
        };
        let d = Distance::Euclidean;
        assert_eq!(UnknownThreshold::Off.resolve(&c, d), None);
        assert_eq!(UnknownThreshold::Fixed(0.25).resolve(&c, d), Some(0.25));
        assert_eq!(UnknownThreshold::Auto.resolve(&c, d), c.threshold(d));
    }

    #[test]
    fn saved_encoding_of_off_and_fixed_is_that_of_an_option() {
        let (mut a, mut b) = ([0u8; 8], [0u8; 8]);
        assert_eq!(
            postcard::to_slice(&UnknownThreshold::Fixed(0.75), &mut a).unwrap(),
            postcard::to_slice(&Some(0.75f32), &mut b).unwrap()
        );
        let (mut a, mut b) = ([0u8; 8], [0u8; 8]);
        assert_eq!(
            postcard::to_slice(&UnknownThreshold::Off, &mut a).unwrap(),
            postcard::to_slice(&None::<f32>, &mut b).unwrap()
        );
    }
}
