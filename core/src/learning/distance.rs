//! Distance functions between feature vectors (paper §3.2, Fig. "different distance
//! functions"; formulas of Cha 2007 as listed in `../shared/spec/protocol.md` §2).
//!
//! `p` is the query (target) vector and `q` a stored instance. Every function is total:
//! zero bins and zero vectors have a defined value (documented per variant), the result is
//! never NaN, and nothing panics. Vectors of different lengths are compared over the
//! shorter prefix; the instance memory guarantees equal dimensions before calling.

use crate::VECTOR;
use crate::learning::quantize::{Affine, Features};
use core::ops::{Add, Mul, Sub};
use serde::{Deserialize, Serialize};
use wide::f32x4;

/// The distance functions lense offers. The first ten are those the paper compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Distance {
    /// 1 − Σ pᵢqᵢ / (‖p‖‖q‖), in [0, 2]. Two zero vectors: 0; one zero vector: 1.
    Cosine,
    /// (1/d) Σ |pᵢ − qᵢ|. Empty vectors: 0.
    Gower,
    /// Σ max(pᵢ, qᵢ) / Σ (pᵢ + qᵢ) = 1 − Σ min / Σ (p + q); identical vectors give 0.5.
    /// When Σ (p + q) ≤ 0 (e.g. two zero vectors): 0.5, the value of identical vectors.
    Motyka,
    /// √Σ (pᵢ − qᵢ)².
    Euclidean,
    /// Σ (pᵢ − qᵢ)² / (Σ pᵢ² + Σ qᵢ²). Two zero vectors: 0.
    Dice,
    /// Bray–Curtis: Σ |pᵢ − qᵢ| / Σ (pᵢ + qᵢ). When Σ (p + q) ≤ 0: 0 if p = q, else 1.
    Sorensen,
    /// Pearson χ²: Σ (pᵢ − qᵢ)² / qᵢ over bins with qᵢ ≠ 0 (zero bins skipped, as the
    /// authors' code does, so the value stays finite).
    PearsonChi2,
    /// Neyman χ²: Σ (pᵢ − qᵢ)² / pᵢ over bins with pᵢ ≠ 0 (zero bins skipped).
    NeymanChi2,
    /// −ln Σ √(pᵢ qᵢ) (negative products count as 0). No overlap at all: `f32::MAX`.
    Bhattacharyya,
    /// Kullback–Leibler Σ p̂ᵢ ln(p̂ᵢ / q̂ᵢ), natural log, of the vectors as distributions:
    /// p̂ = p / Σp and q̂ = max(q / Σq, ε) with ε = [`KL_EPSILON`] (negative entries count as
    /// 0). Normalising keeps it ≥ 0 for descriptors that do not sum to 1 (GOOD sums to 3);
    /// the ε floor makes a bin the instance lacks cost ln(p̂ᵢ/ε) instead of infinity. (The
    /// authors' code skipped such bins, which lets unrelated histograms score 0 or below.)
    /// A zero query gives 0.
    KlDivergence,
    /// Σ |pᵢ − qᵢ| (L1).
    Manhattan,
    /// Cha's squared χ²: Σ (pᵢ − qᵢ)² / (pᵢ + qᵢ) over bins with pᵢ + qᵢ > 0.
    ChiSquared,
    /// Σ |pᵢ − qᵢ| / (|pᵢ| + |qᵢ|) over bins where the denominator is non-zero.
    Canberra,
    /// Symmetric KL (Jeffreys / 2): ½ Σ (p̂ᵢ − q̂ᵢ) ln(max(p̂ᵢ, ε) / max(q̂ᵢ, ε)) of the
    /// normalised vectors, as for [`Distance::KlDivergence`]; every term is ≥ 0.
    SymmetricKl,
}

/// Floor of a normalised bin in the KL divergences (ε).
pub const KL_EPSILON: f32 = 1e-6;

impl Distance {
    /// Every distance, the paper's ten first, in the order of the paper's figure.
    pub const ALL: [Distance; 14] = [
        Distance::Cosine,
        Distance::Gower,
        Distance::Motyka,
        Distance::Euclidean,
        Distance::Dice,
        Distance::Sorensen,
        Distance::PearsonChi2,
        Distance::NeymanChi2,
        Distance::Bhattacharyya,
        Distance::KlDivergence,
        Distance::Manhattan,
        Distance::ChiSquared,
        Distance::Canberra,
        Distance::SymmetricKl,
    ];

    /// The ten the paper compares (the first ten of [`Distance::ALL`]).
    pub const PAPER: &'static [Distance] = Distance::ALL.as_slice().split_at(10).0;

    /// The lower-case name used on the command line and in saved states.
    pub const fn name(self) -> &'static str {
        match self {
            Distance::Cosine => "cosine",
            Distance::Gower => "gower",
            Distance::Motyka => "motyka",
            Distance::Euclidean => "euclidean",
            Distance::Dice => "dice",
            Distance::Sorensen => "sorensen",
            Distance::PearsonChi2 => "pearson",
            Distance::NeymanChi2 => "neyman",
            Distance::Bhattacharyya => "bhattacharyya",
            Distance::KlDivergence => "kl",
            Distance::Manhattan => "manhattan",
            Distance::ChiSquared => "chi2",
            Distance::Canberra => "canberra",
            Distance::SymmetricKl => "symmetric-kl",
        }
    }

    /// The distance called `name` (see [`Distance::name`]).
    pub fn from_name(name: &str) -> Option<Distance> {
        Distance::ALL.into_iter().find(|d| d.name() == name)
    }

    /// The distance's value for two identical vectors: 0.5 for Motyka (Σ max / Σ (p + q) of
    /// p = q), 0 for every other function. Unknown-object calibration measures distances from
    /// it (`learning::unknown`).
    pub const fn floor(self) -> f32 {
        match self {
            Distance::Motyka => 0.5,
            _ => 0.0,
        }
    }

    /// The distance between query `p` and stored instance `q`; never NaN.
    pub fn eval(self, p: &[f32], q: &[f32]) -> f32 {
        self.of_bins(p.iter().copied(), q.iter().copied())
    }

    /// [`Distance::eval`] of two vectors in whichever form their memories store them
    /// ([`crate::learning::quantize`]): quantised bins are read as their values, with no
    /// buffer. Two full-precision vectors give exactly [`Distance::eval`].
    pub fn between(self, p: Features<'_>, q: Features<'_>) -> f32 {
        // The k-NN's case, a full-precision query against a stored vector, has a loop of its
        // own per storage (the bins decoded inline); other pairs decode through `Bins`.
        match (p, q) {
            (Features::F32(p), Features::F32(q)) => self.eval(p, q),
            (Features::F32(p), Features::U8(c, a)) => {
                self.of_bins(p.iter().copied(), decoded(c, a))
            }
            (Features::F32(p), Features::U16(c, a)) => {
                self.of_bins(p.iter().copied(), decoded(c, a))
            }
            (p, q) => self.of_bins(p.bins(), q.bins()),
        }
    }

    /// [`Distance::between`] of full-precision query `p` and [`LANES`] stored vectors at
    /// once, each result bit for bit the one [`Distance::between`] gives: every lane adds its
    /// terms in the same order from the same start, the lanes only run side by side, so the
    /// k-NN scan's additions no longer wait on one dependency chain. Lanes stored in
    /// different forms or of another length than `p`, and the functions that need more than
    /// one pass (cosine's norms, the KL divergences' masses), are evaluated one by one.
    pub fn between_lanes(self, p: &[f32], qs: [Features<'_>; LANES]) -> [f32; LANES] {
        use Features::{F32, U8, U16};
        if let Some(qs) = every_lane(qs, |q| if let F32(q) = q { Some(q) } else { None }) {
            return self.of_lanes(p, qs.map(|q| q.iter().copied()));
        }
        if let Some(qs) = every_lane(qs, |q| if let U8(c, s) = q { Some((c, s)) } else { None }) {
            return self.of_lanes(p, qs.map(|(c, s)| decoded(c, s)));
        }
        if let Some(qs) = every_lane(qs, |q| {
            if let U16(c, s) = q {
                Some((c, s))
            } else {
                None
            }
        }) {
            return self.of_lanes(p, qs.map(|(c, s)| decoded(c, s)));
        }
        qs.map(|q| self.between(F32(p), q))
    }

    fn of_lanes<Q: Bins>(self, p: &[f32], qs: [Q; LANES]) -> [f32; LANES] {
        let one_by_one = |qs: [Q; LANES]| qs.map(|q| self.of_bins(p.iter().copied(), q));
        if qs.iter().any(|q| q.len() != p.len()) {
            return one_by_one(qs);
        }
        let values = match self {
            Distance::Motyka => lane_sums(p, qs, MotykaTerms).map(motyka),
            Distance::Dice => lane_sums(p, qs, DiceTerms).map(dice),
            Distance::Sorensen => lane_sums(p, qs, SorensenTerms).map(sorensen),
            Distance::Euclidean => lane_sum(p, qs, single(SquaredDifference)).map(libm::sqrtf),
            Distance::Manhattan => lane_sum(p, qs, single(AbsoluteDifference)),
            Distance::Gower => {
                lane_sum(p, qs, single(AbsoluteDifference)).map(|s| gower(s, p.len()))
            }
            Distance::PearsonChi2 => lane_sum(p, qs, pearson_term),
            Distance::NeymanChi2 => lane_sum(p, qs, neyman_term),
            Distance::Bhattacharyya => lane_sum(p, qs, bhattacharyya_term).map(bhattacharyya),
            Distance::ChiSquared => lane_sum(p, qs, chi_squared_term),
            Distance::Canberra => lane_sum(p, qs, canberra_term),
            Distance::Cosine | Distance::KlDivergence | Distance::SymmetricKl => {
                return one_by_one(qs);
            }
        };
        values.map(finite)
    }

    /// [`Distance::between_lanes`] of [`WIDE_LANES`] stored vectors in f32x4 lanes
    /// ([`vertical`]), each result again bit for bit [`Distance::between`]'s. `None` unless
    /// the target has SIMD registers ([`VECTOR`]), every lane is full precision and of
    /// `p`'s length, and the function's terms are [`Terms`] (Motyka, Dice, Sorensen,
    /// Euclidean, Manhattan, Gower); the caller then goes on with [`Distance::between_lanes`].
    pub fn between_wide(
        self,
        p: &[f32],
        qs: [Features<'_>; WIDE_LANES],
    ) -> Option<[f32; WIDE_LANES]> {
        if !VECTOR {
            return None;
        }
        let qs = every_lane(qs, |q| {
            if let Features::F32(q) = q {
                Some(q)
            } else {
                None
            }
        })?;
        if qs.iter().any(|q| q.len() != p.len()) {
            return None;
        }
        let values = match self {
            Distance::Motyka => vertical(p, qs, MotykaTerms, 0.0).map(|[x, y]| motyka((x, y))),
            Distance::Dice => vertical(p, qs, DiceTerms, 0.0).map(|[x, y]| dice((x, y))),
            Distance::Sorensen => {
                vertical(p, qs, SorensenTerms, 0.0).map(|[x, y]| sorensen((x, y)))
            }
            Distance::Euclidean => {
                vertical(p, qs, SquaredDifference, sum_start()).map(|[s]| libm::sqrtf(s))
            }
            Distance::Manhattan => vertical(p, qs, AbsoluteDifference, sum_start()).map(|[s]| s),
            Distance::Gower => {
                vertical(p, qs, AbsoluteDifference, sum_start()).map(|[s]| gower(s, p.len()))
            }
            _ => return None,
        };
        Some(values.map(finite))
    }

    fn of_bins<P, Q>(self, p: P, q: Q) -> f32
    where
        P: Bins,
        Q: Bins,
    {
        let value = match self {
            Distance::Cosine => cosine(p, q),
            Distance::Gower => {
                let d = p.len().min(q.len());
                gower(sum(p, q, single(AbsoluteDifference)), d)
            }
            Distance::Motyka => motyka(sums(p, q, MotykaTerms)),
            Distance::Euclidean => libm::sqrtf(sum(p, q, single(SquaredDifference))),
            Distance::Dice => dice(sums(p, q, DiceTerms)),
            Distance::Sorensen => sorensen(sums(p, q, SorensenTerms)),
            Distance::PearsonChi2 => sum(p, q, pearson_term),
            Distance::NeymanChi2 => sum(p, q, neyman_term),
            Distance::Bhattacharyya => bhattacharyya(sum(p, q, bhattacharyya_term)),
            Distance::KlDivergence => kl(p, q, |a, b| {
                if a > 0.0 {
                    a * libm::logf(a / b.max(KL_EPSILON))
                } else {
                    0.0
                }
            }),
            Distance::Manhattan => sum(p, q, single(AbsoluteDifference)),
            Distance::ChiSquared => sum(p, q, chi_squared_term),
            Distance::Canberra => sum(p, q, canberra_term),
            Distance::SymmetricKl => kl(p, q, |a, b| {
                0.5 * (a - b) * libm::logf(a.max(KL_EPSILON) / b.max(KL_EPSILON))
            }),
        };
        finite(value)
    }
}

/// How many stored vectors [`Distance::between_lanes`] compares with the query at once:
/// four lanes of two sums keep eight additions in flight, enough to hide the latency of
/// each. (Eight lanes read memory with more parallelism in a separate loop, but in the
/// scan the compiler stopped inlining the zipped iterators and it ran 2–3× slower.) On x86
/// LLVM already does a bin of the four lanes in one SSE operation per term (`maxps`,
/// `addps`), so four lanes in explicit f32x4 vectors were no faster (GOOD 114 ns against 83
/// per instance): that leaves only two chains of vector additions in flight.
pub const LANES: usize = 4;

/// How many stored vectors [`Distance::between_wide`] compares with the query at once:
/// four f32x4 vectors per sum, eight chains of vector additions in flight.
pub const WIDE_LANES: usize = 16;

/// The lanes of an `f32x4`, and so the stored vectors per vector in [`vertical`]; also the
/// bins it reads of each lane at a time, since its transpose is square.
const WIDTH: usize = 4;

/// The `f32x4`s that hold one sum of all [`WIDE_LANES`] lanes in [`vertical`].
const GROUPS: usize = WIDE_LANES / WIDTH;

/// `qs` as `T`s when `part` finds one in every lane.
fn every_lane<'a, T: Default, const N: usize>(
    qs: [Features<'a>; N],
    part: impl Fn(Features<'a>) -> Option<T>,
) -> Option<[T; N]> {
    let parts = qs.map(part);
    parts
        .iter()
        .all(Option::is_some)
        .then(|| parts.map(Option::unwrap_or_default))
}

/// A distance as returned: NaN becomes `f32::MAX`, infinities the largest finite values.
fn finite(value: f32) -> f32 {
    if value.is_nan() {
        f32::MAX
    } else {
        value.clamp(-f32::MAX, f32::MAX)
    }
}

// The per-bin terms and the final formulas, shared by the one-vector and the lane paths.

/// The arithmetic of the [`Terms`], on one bin (`f32`) or on one bin of four lanes
/// (`f32x4`, in [`vertical`]). Each lane of an `f32x4` addition, subtraction and product is
/// the IEEE single-precision operation `f32` does (wide's `_mm_*_ps` on x86, the `f32`
/// operators in its fallback), and Rust contracts no `a * b + c` into a fused multiply-add in
/// either, so a term written once over `Arith` has the same bits in both.
trait Arith: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> {
    /// The larger of the two; which one when they compare equal (±0 against ∓0) or one is
    /// NaN is left open, as wide's `fast_max` leaves it ([`MotykaTerms`] says why the
    /// distance does not depend on it).
    fn larger(self, other: Self) -> Self;
    /// The value with its sign bit cleared, as [`f32::abs`].
    fn abs(self) -> Self;
}

impl Arith for f32 {
    /// A plain select, one instruction (`maxss`), where `f32::max` adds a NaN fix-up.
    fn larger(self, other: f32) -> f32 {
        if self > other { self } else { other }
    }
    fn abs(self) -> f32 {
        f32::abs(self)
    }
}

impl Arith for f32x4 {
    /// One `maxps` on x86, where wide's exact select is a compare and three mask operations.
    fn larger(self, other: f32x4) -> f32x4 {
        self.fast_max(other)
    }
    /// wide clears the sign bits with a mask, as [`f32::abs`] does.
    fn abs(self) -> f32x4 {
        f32x4::abs(self)
    }
}

/// A distance's per-bin terms, `K` of them, each summed over the bins on its own: one
/// definition for the one-vector and four-lane walks (`f32`) and [`vertical`] (`f32x4`).
trait Terms<const K: usize>: Copy {
    fn of<T: Arith>(self, a: T, b: T) -> [T; K];
}

/// Motyka's terms: the larger bin, and the bins' sum. Any [`Arith::larger`] gives the same
/// distance to the bit, as `f32::max` would: a NaN bin makes Σ (p + q) NaN whichever bin is
/// kept, and the distance of a NaN denominator is 0.5 whatever the numerator; and two bins
/// that compare equal without being the same are ±0 and ∓0, and Σ max starts at +0, so it
/// is never −0, and adding either zero to a sum that is not −0 leaves its bits as they are.
#[derive(Clone, Copy)]
struct MotykaTerms;

impl Terms<2> for MotykaTerms {
    fn of<T: Arith>(self, a: T, b: T) -> [T; 2] {
        [a.larger(b), a + b]
    }
}

fn motyka((num, den): (f32, f32)) -> f32 {
    if den > 0.0 { num / den } else { 0.5 }
}

#[derive(Clone, Copy)]
struct DiceTerms;

impl Terms<2> for DiceTerms {
    fn of<T: Arith>(self, a: T, b: T) -> [T; 2] {
        [(a - b) * (a - b), a * a + b * b]
    }
}

fn dice((num, den): (f32, f32)) -> f32 {
    if den > 0.0 { num / den } else { 0.0 }
}

#[derive(Clone, Copy)]
struct SorensenTerms;

impl Terms<2> for SorensenTerms {
    fn of<T: Arith>(self, a: T, b: T) -> [T; 2] {
        [(a - b).abs(), a + b]
    }
}

fn sorensen((num, den): (f32, f32)) -> f32 {
    if den > 0.0 {
        num / den
    } else if num == 0.0 {
        0.0
    } else {
        1.0
    }
}

fn gower(manhattan: f32, bins: usize) -> f32 {
    if bins == 0 {
        0.0
    } else {
        manhattan / bins as f32
    }
}

#[derive(Clone, Copy)]
struct SquaredDifference;

impl Terms<1> for SquaredDifference {
    fn of<T: Arith>(self, a: T, b: T) -> [T; 1] {
        [(a - b) * (a - b)]
    }
}

#[derive(Clone, Copy)]
struct AbsoluteDifference;

impl Terms<1> for AbsoluteDifference {
    fn of<T: Arith>(self, a: T, b: T) -> [T; 1] {
        [(a - b).abs()]
    }
}

/// A single term as the closure [`sum`] and [`lane_sum`] take.
fn single(term: impl Terms<1>) -> impl Fn(f32, f32) -> f32 {
    move |a, b| term.of(a, b)[0]
}

fn pearson_term(a: f32, b: f32) -> f32 {
    if b != 0.0 { (a - b) * (a - b) / b } else { 0.0 }
}

fn neyman_term(a: f32, b: f32) -> f32 {
    if a != 0.0 { (a - b) * (a - b) / a } else { 0.0 }
}

fn bhattacharyya_term(a: f32, b: f32) -> f32 {
    libm::sqrtf((a * b).max(0.0))
}

fn bhattacharyya(bc: f32) -> f32 {
    if bc > 0.0 { -libm::logf(bc) } else { f32::MAX }
}

fn chi_squared_term(a: f32, b: f32) -> f32 {
    if a + b > 0.0 {
        (a - b) * (a - b) / (a + b)
    } else {
        0.0
    }
}

fn canberra_term(a: f32, b: f32) -> f32 {
    let den = a.abs() + b.abs();
    if den > 0.0 { (a - b).abs() / den } else { 0.0 }
}

/// The start of every sum [`Iterator::sum`] makes, which [`sum`] and [`lane_sum`] keep.
fn sum_start() -> f32 {
    core::iter::empty::<f32>().sum()
}

/// Four values of lanes `WIDTH·g ..`, `read(lane)` of each.
#[inline(always)]
fn group<T>(g: usize, read: impl Fn(usize) -> T) -> [T; WIDTH] {
    let lane = |i: usize| read(WIDTH * g + i);
    [lane(0), lane(1), lane(2), lane(3)]
}

/// The sums of `terms` of `p` against each of `qs` (all of `p`'s length), each from
/// `start`: lane i of the g-th `f32x4` of a sum is stored vector `WIDTH·g + i`, so one vector
/// operation does a bin's arithmetic for four of them, and each lane adds its terms in bin
/// order exactly as the one-vector walk does (bins in blocks of [`WIDTH`], each block's
/// four bins of four lanes read as four vectors and transposed, then the rest one by one).
fn vertical<const K: usize>(
    p: &[f32],
    qs: [&[f32]; WIDE_LANES],
    terms: impl Terms<K>,
    start: f32,
) -> [[f32; K]; WIDE_LANES] {
    let mut acc = [[f32x4::splat(start); GROUPS]; K];
    let mut add = |g: usize, a: f32, b: f32x4| {
        for (s, t) in acc.iter_mut().zip(terms.of(f32x4::splat(a), b)) {
            s[g] += t;
        }
    };
    let (blocks, rest) = p.as_chunks::<WIDTH>();
    for (k, a) in blocks.iter().enumerate() {
        for g in 0..GROUPS {
            let bins = group(g, |lane| {
                f32x4::from_array(qs[lane].as_chunks::<WIDTH>().0[k])
            });
            for (&a, b) in a.iter().zip(f32x4::transpose(bins)) {
                add(g, a, b);
            }
        }
    }
    for (j, &a) in (blocks.len() * WIDTH..).zip(rest) {
        for g in 0..GROUPS {
            add(g, a, f32x4::from_array(group(g, |lane| qs[lane][j])));
        }
    }
    let sums = acc.map(|s| s.map(f32x4::to_array));
    core::array::from_fn(|lane| sums.map(|s| s[lane / WIDTH][lane % WIDTH]))
}

/// [`sums`] of `p` against each of `qs` (all of `p`'s length), bin by bin across the lanes.
fn lane_sums<Q: Bins>(
    p: &[f32],
    [q0, q1, q2, q3]: [Q; LANES],
    terms: impl Terms<2>,
) -> [(f32, f32); LANES] {
    let mut acc = [(0.0f32, 0.0f32); LANES];
    for ((((&a, b0), b1), b2), b3) in p.iter().zip(q0).zip(q1).zip(q2).zip(q3) {
        for (lane, b) in acc.iter_mut().zip([b0, b1, b2, b3]) {
            let [dx, dy] = terms.of(a, b);
            *lane = (lane.0 + dx, lane.1 + dy);
        }
    }
    acc
}

/// [`sum`] of `p` against each of `qs` (all of `p`'s length), from the same start as
/// [`Iterator::sum`], bin by bin across the lanes.
fn lane_sum<Q: Bins>(
    p: &[f32],
    [q0, q1, q2, q3]: [Q; LANES],
    term: impl Fn(f32, f32) -> f32,
) -> [f32; LANES] {
    let mut acc = [sum_start(); LANES];
    for ((((&a, b0), b1), b2), b3) in p.iter().zip(q0).zip(q1).zip(q2).zip(q3) {
        for (lane, b) in acc.iter_mut().zip([b0, b1, b2, b3]) {
            *lane += term(a, b);
        }
    }
    acc
}

/// The values of quantised `codes` of scale `a`, decoded bin by bin as they are read.
fn decoded<C: Copy>(codes: &[C], a: Affine) -> impl Bins + '_
where
    f32: From<C>,
{
    codes.iter().map(move |&c| a.value(f32::from(c)))
}

/// The bins of one vector, as [`Distance::of_bins`] walks them.
trait Bins: ExactSizeIterator<Item = f32> + Clone {}
impl<I: ExactSizeIterator<Item = f32> + Clone> Bins for I {}

fn sum(p: impl Bins, q: impl Bins, term: impl Fn(f32, f32) -> f32) -> f32 {
    p.zip(q).map(|(a, b)| term(a, b)).sum()
}

fn sums(p: impl Bins, q: impl Bins, terms: impl Terms<2>) -> (f32, f32) {
    p.zip(q).fold((0.0, 0.0), |(x, y), (a, b)| {
        let [dx, dy] = terms.of(a, b);
        (x + dx, y + dy)
    })
}

/// Sums `term` over the bins of p and q normalised to distributions (negative entries as
/// 0); a zero query gives 0, a zero instance counts as all-ε.
fn kl(p: impl Bins, q: impl Bins, term: impl Fn(f32, f32) -> f32) -> f32 {
    fn mass(v: impl Bins) -> f32 {
        v.map(|x| x.max(0.0)).sum()
    }
    let (sp, sq) = (mass(p.clone()), mass(q.clone()));
    if sp <= 0.0 {
        return 0.0;
    }
    let norm_q = |b: f32| if sq > 0.0 { b.max(0.0) / sq } else { 0.0 };
    sum(p, q, |a, b| term(a.max(0.0) / sp, norm_q(b)))
}

fn cosine(p: impl Bins, q: impl Bins) -> f32 {
    let np = libm::sqrtf(p.clone().map(|a| a * a).sum());
    let nq = libm::sqrtf(q.clone().map(|b| b * b).sum());
    let dot = sum(p, q, |a, b| a * b);
    match (np > 0.0, nq > 0.0) {
        (true, true) => (1.0 - dot / (np * nq)).clamp(0.0, 2.0),
        (false, false) => 0.0,
        _ => 1.0,
    }
}

#[cfg(test)]
mod tests {
    use super::Distance::{self, *};
    use super::KL_EPSILON;

    const P: [f32; 3] = [0.5, 0.25, 0.25];
    const Q: [f32; 3] = [0.25, 0.25, 0.5];
    const Z: [f32; 3] = [0.0; 3];

    fn close(d: Distance, p: &[f32], q: &[f32], expected: f32) {
        let got = d.eval(p, q);
        assert!(
            (got - expected).abs() < 1e-6,
            "{d:?}: got {got}, expected {expected}"
        );
    }

    // Hand values for P = (½, ¼, ¼), Q = (¼, ¼, ½): differences (¼, 0, −¼).
    #[test]
    fn hand_computed_values() {
        // dot = 1/8 + 1/16 + 1/8 = 5/16; |P|² = |Q|² = 1/4 + 1/16 + 1/16 = 3/8.
        close(Cosine, &P, &Q, 1.0 - (5.0 / 16.0) / (3.0 / 8.0));
        close(Gower, &P, &Q, 0.5 / 3.0);
        // Σmax = ½ + ¼ + ½ = 5/4, Σ(P+Q) = 2.
        close(Motyka, &P, &Q, 0.625);
        close(Euclidean, &P, &Q, (0.125f32).sqrt());
        // Σ(P−Q)² = 1/8; ΣP² + ΣQ² = 3/4.
        close(Dice, &P, &Q, 1.0 / 6.0);
        close(Sorensen, &P, &Q, 0.25);
        // (1/16)/(1/4) + 0 + (1/16)/(1/2) = 1/4 + 1/8.
        close(PearsonChi2, &P, &Q, 0.375);
        close(NeymanChi2, &P, &Q, 0.375);
        // Σ√(PQ) = √(1/8) + 1/4 + √(1/8).
        close(
            Bhattacharyya,
            &P,
            &Q,
            -(2.0 * (0.125f32).sqrt() + 0.25).ln(),
        );
        // ½ ln 2 + 0 + ¼ ln ½ = ¼ ln 2.
        close(KlDivergence, &P, &Q, 0.25 * 2f32.ln());
        close(Manhattan, &P, &Q, 0.5);
        // (1/16)/(3/4) · 2.
        close(ChiSquared, &P, &Q, 1.0 / 6.0);
        close(Canberra, &P, &Q, 2.0 / 3.0);
        // ½[¼ ln 2 + (−¼) ln ½] = ¼ ln 2.
        close(SymmetricKl, &P, &Q, 0.25 * 2f32.ln());
    }

    // P = (½, ¼, ¼) against R = (0.2, 0.3, 0.5): not a permutation of P, so the functions
    // that are not symmetric give different values with the arguments swapped.
    #[test]
    fn asymmetric_pair_tells_the_arguments_apart() {
        const R: [f32; 3] = [0.2, 0.3, 0.5];
        // P − R = (0.3, −0.05, −0.25).
        // 0.09/0.2 + 0.0025/0.3 + 0.0625/0.5 = 0.45 + 1/120 + 0.125.
        close(PearsonChi2, &P, &R, 0.45 + 1.0 / 120.0 + 0.125);
        // 0.09/0.5 + 0.0025/0.25 + 0.0625/0.25.
        close(NeymanChi2, &P, &R, 0.44);
        close(PearsonChi2, &R, &P, 0.44);
        close(NeymanChi2, &R, &P, 0.45 + 1.0 / 120.0 + 0.125);
        // Both sum to 1, so no normalisation: Σ p ln(p/r).
        let kl_pr = 0.5 * 2.5f32.ln() + 0.25 * (5.0f32 / 6.0).ln() + 0.25 * 0.5f32.ln();
        let kl_rp = 0.2 * 0.4f32.ln() + 0.3 * 1.2f32.ln() + 0.5 * 2f32.ln();
        close(KlDivergence, &P, &R, kl_pr);
        close(KlDivergence, &R, &P, kl_rp);
        close(SymmetricKl, &P, &R, 0.5 * (kl_pr + kl_rp));
        close(SymmetricKl, &R, &P, 0.5 * (kl_pr + kl_rp));
        // Σmax = 0.5 + 0.3 + 0.5 over Σ(P+R) = 2.
        close(Motyka, &P, &R, 0.65);
        close(Canberra, &P, &R, 0.3 / 0.7 + 0.05 / 0.55 + 0.25 / 0.75);
        close(
            ChiSquared,
            &P,
            &R,
            0.09 / 0.7 + 0.0025 / 0.55 + 0.0625 / 0.75,
        );
        close(Manhattan, &P, &R, 0.6);
        close(Gower, &P, &R, 0.2);
        close(Sorensen, &P, &R, 0.3);
        // Σ(P−R)² = 0.155; ΣP² = 0.375, ΣR² = 0.38.
        close(Euclidean, &P, &R, 0.155f32.sqrt());
        close(Dice, &P, &R, 0.155 / 0.755);
        // P·R = 0.1 + 0.075 + 0.125 = 0.3.
        close(Cosine, &P, &R, 1.0 - 0.3 / (0.375f32 * 0.38).sqrt());
        let bc = 0.1f32.sqrt() + 0.075f32.sqrt() + 0.125f32.sqrt();
        close(Bhattacharyya, &P, &R, -bc.ln());
        for d in Distance::ALL {
            if !matches!(d, PearsonChi2 | NeymanChi2 | KlDivergence) {
                close(d, &R, &P, d.eval(&P, &R));
            }
        }
    }

    #[test]
    fn identical_vectors() {
        for d in Distance::ALL {
            let expected = match d {
                Motyka => 0.5,
                // −ln Σ P = −ln 1.
                _ => 0.0,
            };
            close(d, &P, &P, expected);
            assert_eq!(
                d.floor(),
                expected,
                "{d:?}: floor() is its identical-vector value"
            );
        }
    }

    #[test]
    fn zero_bins_and_zero_vectors_are_defined() {
        let a = [1.0, 0.0, 0.0];
        let b = [0.0, 1.0, 0.0];
        for d in Distance::ALL {
            for (p, q) in [(&Z, &Z), (&Z, &a), (&a, &Z), (&a, &b), (&b, &a)] {
                let v = d.eval(p, q);
                assert!(!v.is_nan(), "{d:?} gave NaN on {p:?} {q:?}");
            }
        }
        // Documented values on the degenerate pairs.
        close(Cosine, &Z, &Z, 0.0);
        close(Cosine, &Z, &a, 1.0);
        close(Motyka, &Z, &Z, 0.5);
        close(Dice, &Z, &Z, 0.0);
        close(Sorensen, &Z, &Z, 0.0);
        close(Sorensen, &a, &b, 1.0);
        assert_eq!(Bhattacharyya.eval(&a, &b), f32::MAX);
        // a has all its mass where b has none: ln(1/ε).
        close(KlDivergence, &a, &b, (1.0f32 / KL_EPSILON).ln());
        close(KlDivergence, &a, &Z, (1.0f32 / KL_EPSILON).ln());
        close(KlDivergence, &Z, &a, 0.0);
        // Un-normalised copies of the same distribution are at distance 0, never below.
        close(KlDivergence, &[3.0, 1.5, 1.5], &P, 0.0);
        close(SymmetricKl, &[3.0, 1.5, 1.5], &P, 0.0);
        close(PearsonChi2, &a, &Z, 0.0);
        close(NeymanChi2, &a, &Z, 1.0);
        close(ChiSquared, &a, &b, 2.0);
        close(Canberra, &a, &b, 2.0);
    }

    #[test]
    fn nan_input_maps_to_max_not_nan() {
        let n = [f32::NAN, 0.0, 0.0];
        for d in Distance::ALL {
            assert!(!d.eval(&n, &P).is_nan(), "{d:?}");
        }
    }

    /// Quantised vectors are compared through their decoded values: exactly the distance of
    /// the decoded vectors, and close to the full-precision one.
    #[test]
    fn between_reads_quantised_bins_as_their_values() {
        use crate::learning::quantize::{Code, Features};
        const R: [f32; 3] = [0.2, 0.3, 0.5];
        let (mut p8, mut r16) = ([0u8; 3], [0u16; 3]);
        let (sp, sr) = (u8::encode(&P, &mut p8), u16::encode(&R, &mut r16));
        let (fp, fr) = (Features::U8(&p8, sp), Features::U16(&r16, sr));
        let decoded = |f: Features<'_>| -> [f32; 3] {
            let mut out = [0.0; 3];
            out.iter_mut().zip(f.bins()).for_each(|(o, v)| *o = v);
            out
        };
        for d in Distance::ALL {
            let exact = d.eval(&decoded(fp), &decoded(fr));
            assert_eq!(d.between(fp, fr), exact, "{d:?}");
            assert_eq!(
                d.between(Features::F32(&P), Features::F32(&R)),
                d.eval(&P, &R),
                "{d:?}"
            );
            let full = d.eval(&P, &R);
            assert!((d.between(fp, fr) - full).abs() < 0.02, "{d:?}");
        }
    }

    /// Four lanes give each lane's one-vector distance to the bit, for every function, on
    /// vectors with zero, negative, tiny and NaN bins, stored at full precision, as u8 or
    /// u16 codes or mixed; lanes of another length fall back.
    #[test]
    fn lanes_equal_one_vector_distances_bit_for_bit() {
        use super::LANES;
        use crate::learning::quantize::{
            Affine, Code,
            Features::{self, F32, U8, U16},
        };
        let mut state = 0x2545_f491_u32;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state
        };
        let mut vector = |n: usize| -> [f32; 37] {
            let mut v = [0.0f32; 37];
            for x in v.iter_mut().take(n) {
                *x = match next() % 8 {
                    0 => 0.0,
                    1 => -((next() % 1000) as f32) / 997.0,
                    2 => 1e-30,
                    _ => (next() % 100_000) as f32 / 9973.0,
                };
            }
            v
        };
        let p = vector(37);
        let mut qs = [[0.0f32; 37]; LANES];
        for q in qs.iter_mut() {
            *q = vector(37);
        }
        qs[2] = p; // an identical lane
        qs[3][5] = f32::NAN;
        for d in Distance::ALL {
            let lanes = d.between_lanes(&p, qs.each_ref().map(|q| F32(q)));
            for (lane, q) in lanes.iter().zip(&qs) {
                assert_eq!(lane.to_bits(), d.eval(&p, q).to_bits(), "{d:?}");
            }
            // One lane shorter: every lane still gets its own distance.
            let mut short: [&[f32]; LANES] = qs.each_ref().map(|q| q.as_slice());
            short[1] = &qs[1][..36];
            let lanes = d.between_lanes(&p, short.map(F32));
            for (lane, q) in lanes.iter().zip(short) {
                assert_eq!(lane.to_bits(), d.eval(&p, q).to_bits(), "{d:?} short");
            }
            // Quantised lanes, all of one code or mixed.
            let (mut c8, mut c16) = ([[0u8; 37]; LANES], [[0u16; 37]; LANES]);
            let mut s8 = [Affine::default(); LANES];
            let mut s16 = [Affine::default(); LANES];
            for j in 0..LANES {
                s8[j] = u8::encode(&qs[j], &mut c8[j]);
                s16[j] = u16::encode(&qs[j], &mut c16[j]);
            }
            let u8s: [Features<'_>; LANES] = core::array::from_fn(|j| U8(&c8[j], s8[j]));
            let u16s: [Features<'_>; LANES] = core::array::from_fn(|j| U16(&c16[j], s16[j]));
            let mut mixed = u8s;
            mixed[1] = F32(&qs[1]);
            mixed[2] = u16s[2];
            for lanes in [u8s, u16s, mixed] {
                let got = d.between_lanes(&p, lanes);
                for (g, q) in got.iter().zip(lanes) {
                    assert_eq!(g.to_bits(), d.between(F32(&p), q).to_bits(), "{d:?} codes");
                }
            }
        }
        // Motyka's select is `f32::max` to the bit, NaN and signed zeros included.
        let mut signed = p;
        signed[0] = -0.0;
        signed[1] = f32::NAN;
        for q in qs.iter().chain([&signed, &p]) {
            for (a, b) in [(&p, q), (q, &p), (&signed, q), (q, &signed)] {
                let (num, den) = a.iter().zip(b).fold((0.0f32, 0.0f32), |(x, y), (&a, &b)| {
                    (x + a.max(b), y + (a + b))
                });
                let expected = super::finite(if den > 0.0 { num / den } else { 0.5 });
                assert_eq!(Motyka.eval(a, b).to_bits(), expected.to_bits());
            }
        }
        // Empty vectors too (the sums' start values).
        for d in Distance::ALL {
            let lanes = d.between_lanes(&[], [F32(&[]); LANES]);
            assert!(
                lanes
                    .iter()
                    .all(|v| v.to_bits() == d.eval(&[], &[]).to_bits())
            );
        }
    }

    /// Every length from 0 to 13 runs the wide walk's blocks of four bins, its remainder,
    /// or both; on random bins with ±0 and NaN every lane of [`Distance::between_wide`] and
    /// [`Distance::between_lanes`] (full precision, u8 and u16 codes) is still
    /// [`Distance::between`] to the bit. The wide walk declines a short or quantised lane.
    #[test]
    fn lanes_of_every_length_equal_one_vector_distances_bit_for_bit() {
        use super::{LANES, WIDE_LANES};
        use crate::VECTOR;
        use crate::learning::quantize::{
            Affine, Code,
            Features::{self, F32, U8, U16},
        };
        let mut state = 0x9e37_79b9_u32;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state
        };
        const N: usize = 13;
        let mut bin = || match next() % 10 {
            0 => 0.0,
            1 => -0.0,
            2 => f32::NAN,
            3 => -((next() % 1000) as f32) / 997.0,
            _ => (next() % 100_000) as f32 / 9973.0,
        };
        let wide_terms = [Motyka, Dice, Sorensen, Euclidean, Manhattan, Gower];
        for len in 0..=N {
            for _ in 0..20 {
                let p: [f32; N] = core::array::from_fn(|_| bin());
                let mut qs = [[0.0f32; N]; WIDE_LANES];
                qs.iter_mut().flatten().for_each(|x| *x = bin());
                let (mut c8, mut c16) = ([[0u8; N]; LANES], [[0u16; N]; LANES]);
                let mut s8 = [Affine::default(); LANES];
                let mut s16 = [Affine::default(); LANES];
                for j in 0..LANES {
                    s8[j] = u8::encode(&qs[j][..len], &mut c8[j][..len]);
                    s16[j] = u16::encode(&qs[j][..len], &mut c16[j][..len]);
                }
                let wide: [Features<'_>; WIDE_LANES] = core::array::from_fn(|j| F32(&qs[j][..len]));
                let f32s: [Features<'_>; LANES] = core::array::from_fn(|j| wide[j]);
                let u8s = core::array::from_fn(|j| U8(&c8[j][..len], s8[j]));
                let u16s = core::array::from_fn(|j| U16(&c16[j][..len], s16[j]));
                let p = &p[..len];
                for d in Distance::ALL {
                    for lanes in [f32s, u8s, u16s] {
                        let got = d.between_lanes(p, lanes);
                        for (g, q) in got.iter().zip(lanes) {
                            let expected = d.between(F32(p), q);
                            assert_eq!(g.to_bits(), expected.to_bits(), "{d:?} {len} {q:?}");
                        }
                    }
                    let got = d.between_wide(p, wide);
                    assert_eq!(got.is_some(), VECTOR && wide_terms.contains(&d), "{d:?}");
                    for (g, q) in got.iter().flatten().zip(wide) {
                        let expected = d.between(F32(p), q);
                        assert_eq!(g.to_bits(), expected.to_bits(), "{d:?} {len} {q:?}");
                    }
                    let mut other = wide;
                    other[7] = u8s[0];
                    assert_eq!(d.between_wide(p, other), None);
                    if len > 0 {
                        other[7] = F32(&qs[7][..len - 1]);
                        assert_eq!(d.between_wide(p, other), None);
                    }
                }
            }
        }
    }

    #[test]
    fn names_round_trip() {
        for d in Distance::ALL {
            assert_eq!(Distance::from_name(d.name()), Some(d));
        }
        assert_eq!(Distance::from_name("nope"), None);
        assert_eq!(Distance::PAPER.len(), 10);
    }
}
