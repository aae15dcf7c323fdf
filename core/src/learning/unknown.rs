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
//! **Threshold** (`auto`). A high quantile of the within distribution in log space, under
//! a normal model: `x = μw + z·σw` with `z = ` [`WITHIN_Z`] (1.645, the 95th percentile of a normal
//! distribution), then `t = d₀ + eˣ`. A view of a taught category is like a left-out instance
//! of its category, so under a log-normal model of the within distances about 5 % of known
//! views fall beyond `t`; everything farther is unknown. The bound is set from what a *known*
//! view looks like only, which is what the cost on known views depends on: the across
//! distances (the other side of the decision) overlap the within ones heavily with few views
//! per category, and a rule placed between the two (below) pays for its recall with known
//! views answered unknown. (Leave-one-out within distances come from a category one view
//! smaller than the memory the question meets, so they run slightly large and the bound errs
//! towards *known*.) Until the within summary has two samples and a spread (`σw > 0`) there
//! is no threshold and the learner never answers unknown. Measured on the simulated
//! restaurant set (`REPRODUCTION.md`, "Open set"), the ESF+GOOD+VFH ensemble loses 0.0088 of
//! known accuracy and answers unknown for 0.56 of the views of never-taught categories with
//! 20 views per category; with 3 views it loses 0.0004 and catches 0.12: so few views do not
//! separate known from unknown by distance, whatever the threshold.
//!
//! **Novelty** (how far a view is, [`Threshold::novelty`]): `((d − d₀) / (t − d₀))^(1/σ)`, the
//! distance over the threshold in log space and in units of the learner's spread σ (σw for
//! `auto`, 1 for a fixed threshold). For `auto`, `ln novelty = (ln(d − d₀) − μw) / σw − z`: the
//! view's standard score on the within distribution less `z`, the same scale for every
//! member whatever its distance function, so the ensemble can average them
//! ([`super::ensemble`]). Above 1 is unknown either way.
//!
//! **Midpoint** (`midpoint`, the first rule, kept for a robot that would rather ask than
//! guess): midway between the two log means, `x = (μw + μa) / 2`, where two normal densities
//! of equal (pooled) variance cross, the geometric mean of the typical within- and
//! across-category distances. Measured on the simulated restaurant set with three views per
//! category (`REPRODUCTION.md`, "Open set"), the ESF+GOOD+VFH ensemble answers unknown for
//! 0.71 of the views of never-taught categories but loses 0.14 of known accuracy (views the
//! memory would have named right; 0.72 and 0.16 with the median ensemble of the first
//! measurement). It needs both summaries and `μa > μw`. (The point of equal standard scores,
//! `(μw·σa + μa·σw) / (σw + σa)`, was tried before it: the across distances of a small
//! memory are tightly spread, which pulled it close to the across mean and let most unknown
//! views through.)
//!
//! **Separation.** `(μa − μw) / σ²` with the pooled variance `σ² = (σw² + σa²) / 2`: the
//! weight of the learner's log distance in a naive-Bayes combination of the members'
//! likelihood ratios ([`super::ensemble::Fusion::Distance`]).
//!
//! The state is a few numbers per learner (no heap), saved with the memory.

use crate::learning::{
    distance::Distance, knn::for_each_distance, labels::CategoryId, memory::Storage,
};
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
    /// Unknown when the nearest instance is farther than the calibrated threshold, the 95th
    /// percentile of the within distances ([`Calibration::threshold`]).
    Auto,
    /// Unknown beyond the midpoint of the within and across log means
    /// ([`Calibration::midpoint`]): more unknown answers, known views among them.
    /// Added after `Auto`, so memories saved before it read unchanged.
    Midpoint,
}

impl UnknownThreshold {
    /// The threshold in force given the learner's calibration (`None`: never unknown).
    pub fn resolve(self, calibration: &Calibration, distance: Distance) -> Option<Threshold> {
        let floor = distance.floor();
        match self {
            UnknownThreshold::Off => None,
            UnknownThreshold::Fixed(t) => Some(Threshold {
                distance: t,
                floor,
                log_scale: 1.0,
            }),
            UnknownThreshold::Auto => calibration.threshold(distance).map(|t| Threshold {
                distance: t,
                floor,
                log_scale: calibration.within.std_dev(),
            }),
            UnknownThreshold::Midpoint => calibration.midpoint(distance).map(|t| Threshold {
                distance: t,
                floor,
                log_scale: 1.0,
            }),
        }
    }

    /// True for the modes that read the calibration (`Auto`, `Midpoint`).
    pub const fn is_calibrated(self) -> bool {
        matches!(self, UnknownThreshold::Auto | UnknownThreshold::Midpoint)
    }
}

/// The standard score beyond which `auto` answers unknown: the one-sided 95 % point of a
/// normal distribution (module documentation).
pub const WITHIN_Z: f32 = 1.645;

/// A resolved unknown threshold: the distance, the distance function's floor and the log
/// scale the novelty is measured in (module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Threshold {
    /// A view whose nearest instance is farther than this is unknown.
    pub distance: f32,
    /// The distance function's value for identical vectors, `d₀`.
    pub floor: f32,
    /// σ of the novelty: the within spread for `auto`, 1 otherwise.
    pub log_scale: f32,
}

impl Threshold {
    /// `((d − d₀) / (t − d₀))^(1/σ)` for a nearest distance `d` (module documentation): above
    /// 1 exactly when `d > t`, 0 for a view identical to a stored one (the ensemble's
    /// geometric mean then says known, [`super::ensemble`]). A threshold at or below the floor (`t − d₀ < MIN_OFFSET`: every view beyond it is
    /// unknown) gives ∞ beyond it and 0 otherwise. Never NaN for finite inputs.
    pub fn novelty(&self, d: f32) -> f32 {
        let span = self.distance - self.floor;
        if span.is_nan() || span < MIN_OFFSET {
            return if d > self.distance {
                f32::INFINITY
            } else {
                0.0
            };
        }
        let ratio = (d - self.floor).max(0.0) / span;
        if self.log_scale == 1.0 || self.log_scale.is_nan() || self.log_scale <= 0.0 {
            ratio
        } else {
            libm::powf(ratio, 1.0 / self.log_scale)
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

    /// The calibrated `auto` threshold for `distance`, `d₀ + exp(μw + z·σw)` with `z =`
    /// [`WITHIN_Z`] (module documentation); `None` while the within summary has fewer than
    /// two samples or no spread.
    pub fn threshold(&self, distance: Distance) -> Option<f32> {
        let w = &self.within;
        let spread = w.std_dev();
        if w.count < 2 || spread.is_nan() || spread <= 0.0 {
            return None;
        }
        let t = distance.floor() + libm::expf(w.mean + WITHIN_Z * spread);
        t.is_finite().then_some(t)
    }

    /// The `midpoint` threshold for `distance`, `d₀ + exp((μw + μa) / 2)` (module
    /// documentation); `None` while there is not enough evidence or the categories do not
    /// separate.
    pub fn midpoint(&self, distance: Distance) -> Option<f32> {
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
            for_each_distance(memory, memory.len(), query, distance, |j, l, d| {
                let nearest = if l == label { &mut same } else { &mut other };
                if j != i && d < *nearest {
                    *nearest = d;
                }
            });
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
    fn threshold_is_the_95th_percentile_of_the_within_log_distances() {
        // within: ln d ∈ {−3, −1} → μ −2, σ² 2 (σ √2); across ignored.
        // x = −2 + 1.645·√2 = 0.32638; t = e^x = 1.38595 (Euclidean, floor 0).
        let c = Calibration {
            within: summary(&[-3.0, -1.0]),
            across: summary(&[-1.5, -0.5]),
            ..Calibration::new()
        };
        let x = -2.0 + WITHIN_Z * core::f32::consts::SQRT_2;
        assert!((x - 0.326_38).abs() < 1e-4);
        let t = c.threshold(Distance::Euclidean).unwrap();
        assert!((t - 1.385_95).abs() < 1e-4, "{t}");
        // Motyka adds its floor 0.5.
        let m = c.threshold(Distance::Motyka).unwrap();
        assert!((m - 0.5 - 1.385_95).abs() < 1e-4);
        // The across summary plays no part: one category only, or across below within.
        let one_category = Calibration {
            within: summary(&[-3.0, -1.0]),
            ..Calibration::new()
        };
        assert_eq!(one_category.threshold(Distance::Euclidean), Some(t));
        let inverted = Calibration {
            within: summary(&[-3.0, -1.0]),
            across: summary(&[-5.0, -4.0]),
            ..Calibration::new()
        };
        assert_eq!(inverted.threshold(Distance::Euclidean), Some(t));
    }

    #[test]
    fn midpoint_is_midway_between_the_log_means_and_separation_is_pooled() {
        // within: ln d ∈ {−3, −1} → μ −2, σ² 2; across: {−1.5, −0.5} → μ −1, σ² ½.
        // x = (−2 − 1) / 2 = −1.5; separation (−1 + 2) / ((2 + ½) / 2) = 0.8.
        let c = Calibration {
            within: summary(&[-3.0, -1.0]),
            across: summary(&[-1.5, -0.5]),
            ..Calibration::new()
        };
        let t = c.midpoint(Distance::Euclidean).unwrap();
        assert!((t - libm::expf(-1.5)).abs() < 1e-5, "{t}");
        assert!((c.separation().unwrap() - 0.8).abs() < 1e-5);
        // Motyka adds its floor 0.5.
        let m = c.midpoint(Distance::Motyka).unwrap();
        assert!((m - 0.5 - libm::expf(-1.5)).abs() < 1e-5);
        // No spread at all: a midpoint, but no separation weight and no `auto` threshold.
        let z = Calibration {
            within: summary(&[-2.0, -2.0]),
            across: summary(&[0.0, 0.0]),
            ..Calibration::new()
        };
        assert!((z.midpoint(Distance::Euclidean).unwrap() - libm::expf(-1.0)).abs() < 1e-5);
        assert_eq!(z.separation(), None);
        assert_eq!(z.threshold(Distance::Euclidean), None);
    }

    #[test]
    fn no_threshold_without_evidence_or_separation() {
        assert_eq!(Calibration::new().threshold(Distance::Euclidean), None);
        assert_eq!(Calibration::new().midpoint(Distance::Euclidean), None);
        // One within sample: neither rule.
        let one = Calibration {
            within: summary(&[-3.0]),
            across: summary(&[0.0, 1.0]),
            ..Calibration::new()
        };
        assert_eq!(one.threshold(Distance::Euclidean), None);
        assert_eq!(one.midpoint(Distance::Euclidean), None);
        // Categories that do not separate: no midpoint (the `auto` bound still exists).
        let inverted = Calibration {
            within: summary(&[0.0, 1.0]),
            across: summary(&[-1.0, 0.0]),
            ..Calibration::new()
        };
        assert_eq!(inverted.midpoint(Distance::Euclidean), None);
        assert!(inverted.threshold(Distance::Euclidean).is_some());
    }

    #[test]
    fn novelty_is_the_log_distance_over_the_threshold_in_units_of_the_spread() {
        // Floor 0.5, t = 0.5 + e^0 = 1.5, σ = ½. d = 0.5 + e^0.25: ln((d − d₀)/(t − d₀)) =
        // 0.25 → novelty e^(0.25/0.5) = e^0.5 = 1.64872 (unknown: d > t).
        let auto = Threshold {
            distance: 1.5,
            floor: 0.5,
            log_scale: 0.5,
        };
        let d = 0.5 + libm::expf(0.25);
        assert!((auto.novelty(d) - 1.648_72).abs() < 1e-4);
        // Inside the threshold by e^−0.5: novelty e^−1.
        assert!((auto.novelty(0.5 + libm::expf(-0.5)) - libm::expf(-1.0)).abs() < 1e-5);
        // At the threshold, 1; at the floor (an identical view), 0.
        assert!((auto.novelty(1.5) - 1.0).abs() < 1e-6);
        assert_eq!(auto.novelty(0.5), 0.0);
        // A threshold at or below the floor (Motyka's 0.5, `--unknown 0`): everything beyond
        // it is infinitely novel, so no geometric mean can pull it back to known.
        let zero = Threshold {
            distance: 0.0,
            floor: 0.5,
            log_scale: 1.0,
        };
        assert_eq!(zero.novelty(0.5), f32::INFINITY);
        assert_eq!(zero.novelty(0.0), 0.0);
        // σ = 1 (fixed thresholds): the plain ratio (0.75 − 0.5) / (0.625 − 0.5) = 2.
        let fixed = Threshold {
            distance: 0.625,
            floor: 0.5,
            log_scale: 1.0,
        };
        assert!((fixed.novelty(0.75) - 2.0).abs() < 1e-5);
        // A degenerate scale falls back to the ratio rather than NaN.
        let flat = Threshold {
            log_scale: 0.0,
            ..fixed
        };
        assert!((flat.novelty(0.75) - 2.0).abs() < 1e-5);
    }

    /// The leave-one-out pass compares four instances at a time; on memories whose length is
    /// no multiple of four, full precision and u8 (one by one), the summaries are those of a
    /// plain double loop.
    #[test]
    fn rebuild_in_lanes_equals_the_double_loop() {
        fn brute<S: Storage>(m: &S, distance: Distance) -> (LogSummary, LogSummary) {
            let (mut w, mut a) = (LogSummary::default(), LogSummary::default());
            for i in 0..m.len() {
                let (li, qi) = m.instance(i).unwrap();
                let (mut same, mut other) = (f32::INFINITY, f32::INFINITY);
                for j in (0..m.len()).filter(|&j| j != i) {
                    let (lj, qj) = m.instance(j).unwrap();
                    let d = distance.between(qi, qj);
                    let nearest = if lj == li { &mut same } else { &mut other };
                    *nearest = nearest.min(d);
                }
                if same.is_finite() {
                    w.add(same, distance.floor());
                }
                if other.is_finite() {
                    a.add(other, distance.floor());
                }
            }
            (w, a)
        }
        let mut f: FixedMemory<16, 3> = FixedMemory::new();
        let mut q: FixedMemory<16, 3, u8> = FixedMemory::new();
        for i in 0..13u16 {
            let x = f32::from(i);
            let v = [0.1 + 0.07 * x, 0.5 - 0.03 * x, 0.2 + 0.01 * x * x];
            f.push(CategoryId(i % 3), &v).unwrap();
            q.push(CategoryId(i % 3), &v).unwrap();
        }
        for distance in [
            Distance::Motyka,
            Distance::Euclidean,
            Distance::KlDivergence,
        ] {
            let mut c = Calibration::new();
            c.rebuild(&f, distance);
            assert_eq!((c.within, c.across), brute(&f, distance), "{distance:?}");
            c.rebuild(&q, distance);
            assert_eq!((c.within, c.across), brute(&q, distance), "{distance:?} u8");
        }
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
        let at = |mode: UnknownThreshold| mode.resolve(&c, d).map(|t| (t.distance, t.log_scale));
        assert_eq!(at(UnknownThreshold::Off), None);
        assert_eq!(at(UnknownThreshold::Fixed(0.25)), Some((0.25, 1.0)));
        let spread = c.within.std_dev();
        assert!((spread - core::f32::consts::SQRT_2).abs() < 1e-5);
        assert_eq!(
            at(UnknownThreshold::Auto),
            Some((c.threshold(d).unwrap(), spread))
        );
        assert_eq!(
            at(UnknownThreshold::Midpoint),
            Some((c.midpoint(d).unwrap(), 1.0))
        );
        assert!(
            UnknownThreshold::Auto.is_calibrated() && UnknownThreshold::Midpoint.is_calibrated()
        );
        assert!(!UnknownThreshold::Off.is_calibrated());
        assert!(!UnknownThreshold::Fixed(1.0).is_calibrated());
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
        // `Auto` keeps its tag (2), `Midpoint` comes after it (3).
        let mut a = [0u8; 8];
        assert_eq!(
            postcard::to_slice(&UnknownThreshold::Auto, &mut a).unwrap(),
            &[2]
        );
        assert_eq!(
            postcard::to_slice(&UnknownThreshold::Midpoint, &mut a).unwrap(),
            &[3]
        );
    }
}
