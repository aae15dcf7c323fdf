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
    /// k-NN scan's additions no longer wait on one dependency chain. The functions whose sums
    /// are split into [`BLOCK`] partials (Motyka, Dice, Sorensen, Euclidean, Manhattan,
    /// Gower) read each stored vector four bins at a time into one `f32x4` of partials; the
    /// others add bin by bin across the lanes. Lanes stored in different forms or of another
    /// length than `p`, and the functions that need more than one pass (cosine's norms, the KL
    /// divergences' masses), are evaluated one by one.
    pub fn between_lanes(self, p: &[f32], qs: [Features<'_>; LANES]) -> [f32; LANES] {
        use Features::{F32, U8, U16};
        let fit = |lens: [usize; LANES]| lens.iter().all(|&len| len == p.len());
        match qs {
            [F32(q0), F32(q1), F32(q2), F32(q3)]
                if fit([q0.len(), q1.len(), q2.len(), q3.len()]) =>
            {
                self.of_lanes(p, [q0, q1, q2, q3])
            }
            [U8(c0, s0), U8(c1, s1), U8(c2, s2), U8(c3, s3)]
                if fit([c0.len(), c1.len(), c2.len(), c3.len()]) =>
            {
                self.of_lanes(p, codes([c0, c1, c2, c3], [s0, s1, s2, s3]))
            }
            [U16(c0, s0), U16(c1, s1), U16(c2, s2), U16(c3, s3)]
                if fit([c0.len(), c1.len(), c2.len(), c3.len()]) =>
            {
                self.of_lanes(p, codes([c0, c1, c2, c3], [s0, s1, s2, s3]))
            }
            _ => qs.map(|q| self.between(F32(p), q)),
        }
    }

    /// [`Distance::between_lanes`] of stored vectors of `p`'s length, all in one form.
    fn of_lanes<Q: Stored>(self, p: &[f32], qs: [Q; LANES]) -> [f32; LANES] {
        if let Some(values) = self.of_partials(p.len(), LaneSums { p, qs }) {
            return values.map(finite);
        }
        let bins = qs.map(Stored::bins);
        let values = match self {
            Distance::PearsonChi2 => lane_sum(p, bins, pearson_term),
            Distance::NeymanChi2 => lane_sum(p, bins, neyman_term),
            Distance::Bhattacharyya => lane_sum(p, bins, bhattacharyya_term).map(bhattacharyya),
            Distance::ChiSquared => lane_sum(p, bins, chi_squared_term),
            Distance::Canberra => lane_sum(p, bins, canberra_term),
            _ => return bins.map(|q| self.of_bins(p.iter().copied(), q)),
        };
        values.map(finite)
    }

    /// The value of a function whose sums are [`Terms`] split into [`BLOCK`] partials, from
    /// the sums `partials` computes for each of its `N` vectors of `bins` bins; `None` for
    /// the other functions. One list of those functions for the one-vector and lane paths.
    fn of_partials<const N: usize>(
        self,
        bins: usize,
        partials: impl Partials<N>,
    ) -> Option<[f32; N]> {
        Some(match self {
            Distance::Motyka => ratio(partials, MotykaTerms, motyka),
            Distance::Dice => ratio(partials, DiceTerms, dice),
            Distance::Sorensen => ratio(partials, SorensenTerms, sorensen),
            Distance::Euclidean => single(partials, SquaredDifference).map(libm::sqrtf),
            Distance::Manhattan => single(partials, AbsoluteDifference),
            Distance::Gower => single(partials, AbsoluteDifference).map(|s| gower(s, bins)),
            _ => return None,
        })
    }

    fn of_bins<P, Q>(self, p: P, q: Q) -> f32
    where
        P: Bins,
        Q: Bins,
    {
        let value = match self {
            Distance::Cosine => cosine(p, q),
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
            Distance::ChiSquared => sum(p, q, chi_squared_term),
            Distance::Canberra => sum(p, q, canberra_term),
            Distance::SymmetricKl => kl(p, q, |a, b| {
                0.5 * (a - b) * libm::logf(a.max(KL_EPSILON) / b.max(KL_EPSILON))
            }),
            // Motyka, Dice, Sorensen, Euclidean, Manhattan, Gower (the arms above are every
            // other function, so `of_partials` always has the value).
            _ => {
                let bins = p.len().min(q.len());
                let [value] = self
                    .of_partials(bins, OneVector { p, q })
                    .unwrap_or([f32::NAN]);
                value
            }
        };
        finite(value)
    }
}

/// Each lane's codes with its scale.
fn codes<C>(codes: [&[C]; LANES], scales: [Affine; LANES]) -> [Codes<'_, C>; LANES] {
    let [c0, c1, c2, c3] = codes;
    let [s0, s1, s2, s3] = scales;
    [Codes(c0, s0), Codes(c1, s1), Codes(c2, s2), Codes(c3, s3)]
}

/// How many stored vectors [`Distance::between_lanes`] compares with the query at once:
/// with two sums of [`BLOCK`] partials each, eight chains of vector additions in flight,
/// enough to hide the latency of each.
pub const LANES: usize = 4;

/// How the functions summed over [`Terms`] order their additions: bin `j` goes to partial
/// sum `j mod BLOCK`, each partial adds its bins in bin order from the sum's start, and the
/// sum is `(s₀ + s₁) + (s₂ + s₃)`. One `f32x4` holds the four partials of one vector, so the
/// k-NN scan reads four consecutive bins of a stored vector into one vector register and
/// adds them with one operation per term, with no rearranging of the stored layout; the
/// one-vector walk ([`OneVector`]) adds in the same order, so both give the same bits.
/// (Summing in plain bin order needs the lanes to be stored vectors instead, hence a 4 × 4
/// transpose of every four bins of four vectors: the k-NN scan ran 893 instructions per
/// stored GOOD vector so, 522 in blocks.) Either order is exact arithmetic's rounded; the two
/// differ in the last bits only.
const BLOCK: usize = 4;

/// A distance as returned: NaN becomes `f32::MAX`, infinities the largest finite values.
fn finite(value: f32) -> f32 {
    if value.is_nan() {
        f32::MAX
    } else {
        value.clamp(-f32::MAX, f32::MAX)
    }
}

// The per-bin terms and the final formulas, shared by the one-vector and the lane paths.

/// The arithmetic of the [`Terms`], on one bin (`f32`) or on a block of four bins
/// (`f32x4`, in [`LaneSums`]). Each lane of an `f32x4` addition, subtraction and product is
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
/// definition for the one-vector walk (`f32`) and the lanes (`f32x4`).
trait Terms<const K: usize>: Copy {
    /// Whether a term of the query's bins alone ([`Terms::query`]) is summed too.
    const QUERY: bool = false;
    /// The terms of query bin `a` and stored bin `b`.
    fn of<T: Arith>(self, a: T, b: T) -> [T; K];
    /// The term of query bin `a` alone, where [`Terms::QUERY`]: the Σ p (or Σ p²) of a
    /// denominator Σ p + Σ q, summed once for all the lanes where Σ (p + q) would cost an
    /// addition per lane and bin (the scan is bound by its additions).
    fn query<T: Arith>(self, a: T) -> T {
        a
    }
}

/// Motyka's terms: the larger bin and the stored bin, with the query's bin alone (the
/// denominator is Σ p + Σ q). Any [`Arith::larger`] gives the same distance to the bit, as
/// `f32::max` would: a NaN bin makes Σ p or Σ q NaN whichever bin is kept, and the
/// distance of a NaN denominator is 0.5 whatever the numerator; and two bins
/// that compare equal without being the same are ±0 and ∓0, and Σ max starts at +0, so it
/// is never −0, and adding either zero to a sum that is not −0 leaves its bits as they are.
#[derive(Clone, Copy)]
struct MotykaTerms;

impl Terms<2> for MotykaTerms {
    const QUERY: bool = true;
    fn of<T: Arith>(self, a: T, b: T) -> [T; 2] {
        [b.larger(a), b]
    }
}

fn motyka((num, den): (f32, f32)) -> f32 {
    if den > 0.0 { num / den } else { 0.5 }
}

#[derive(Clone, Copy)]
struct DiceTerms;

/// Dice's terms: the squared difference and the stored bin squared, with the query's bin
/// squared alone (the denominator is Σ p² + Σ q²).
impl Terms<2> for DiceTerms {
    const QUERY: bool = true;
    fn of<T: Arith>(self, a: T, b: T) -> [T; 2] {
        [(a - b) * (a - b), b * b]
    }
    fn query<T: Arith>(self, a: T) -> T {
        a * a
    }
}

fn dice((num, den): (f32, f32)) -> f32 {
    if den > 0.0 { num / den } else { 0.0 }
}

#[derive(Clone, Copy)]
struct SorensenTerms;

/// Sorensen's terms: the absolute difference and the stored bin, with the query's bin
/// alone (the denominator is Σ p + Σ q).
impl Terms<2> for SorensenTerms {
    const QUERY: bool = true;
    fn of<T: Arith>(self, a: T, b: T) -> [T; 2] {
        [(a - b).abs(), b]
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

/// Computes a [`Terms`] distance's sums, split into [`BLOCK`] partials, for `N` vectors.
trait Partials<const N: usize> {
    /// The sum of the query's terms (0 unless [`Terms::QUERY`]), and the `K` sums of
    /// `terms` of each vector; every partial from `start`.
    fn sums<const K: usize, T: Terms<K>>(self, terms: T, start: f32) -> (f32, [[f32; K]; N]);
}

/// The values of a function that divides a sum over the pairs of bins by Σ p + Σ q (Σ p²
/// + Σ q² for Dice): `value((numerator, denominator))` of each vector.
fn ratio<const N: usize>(
    partials: impl Partials<N>,
    terms: impl Terms<2>,
    value: fn((f32, f32)) -> f32,
) -> [f32; N] {
    let (p, sums) = partials.sums(terms, 0.0);
    sums.map(|[num, q]| value((num, p + q)))
}

/// The sum of a function's one term, from the start of [`Iterator::sum`].
fn single<const N: usize>(partials: impl Partials<N>, terms: impl Terms<1>) -> [f32; N] {
    partials.sums(terms, sum_start()).1.map(|[s]| s)
}

/// One pair of vectors, bin by bin: the definition of the [`BLOCK`] order.
struct OneVector<P, Q> {
    p: P,
    q: Q,
}

impl<P: Bins, Q: Bins> Partials<1> for OneVector<P, Q> {
    fn sums<const K: usize, T: Terms<K>>(self, terms: T, start: f32) -> (f32, [[f32; K]; 1]) {
        let mut query = [[start; BLOCK]];
        let mut partials = [[start; BLOCK]; K];
        for (j, (a, b)) in self.p.zip(self.q).enumerate() {
            if T::QUERY {
                add_bin(&mut query, j, [terms.query(a)]);
            }
            add_bin(&mut partials, j, terms.of(a, b));
        }
        let [query] = query.map(combine);
        (if T::QUERY { query } else { 0.0 }, [partials.map(combine)])
    }
}

/// Query `p` against [`LANES`] stored vectors of its length: a block of four bins of each
/// in one `f32x4` of partials, the remaining bins (fewer than four) one by one.
struct LaneSums<'a, Q> {
    p: &'a [f32],
    qs: [Q; LANES],
}

impl<Q: Stored> Partials<LANES> for LaneSums<'_, Q> {
    fn sums<const K: usize, T: Terms<K>>(self, terms: T, start: f32) -> (f32, [[f32; K]; LANES]) {
        let (blocks, rest) = self.p.as_chunks::<BLOCK>();
        let mut query = f32x4::splat(start);
        let mut acc = [[f32x4::splat(start); K]; LANES];
        if VECTOR {
            // The four lanes in step, one query block for all of them.
            let [q0, q1, q2, q3] = self.qs.map(Stored::blocks);
            for ((((&a, b0), b1), b2), b3) in blocks.iter().zip(q0).zip(q1).zip(q2).zip(q3) {
                let a = f32x4::from(a);
                if T::QUERY {
                    query += terms.query(a);
                }
                for (acc, b) in acc.iter_mut().zip([b0, b1, b2, b3]) {
                    add_terms(acc, terms.of(a, b));
                }
            }
        } else {
            // Without SIMD registers an f32x4 is four f32s: the four lanes in step would
            // need 36 accumulators, past a scalar FPU's registers (32 on the Cortex-M4F),
            // so the lanes come one after the other, the same additions in the same order.
            if T::QUERY {
                for &a in blocks {
                    query += terms.query(f32x4::from(a));
                }
            }
            for (acc, q) in acc.iter_mut().zip(self.qs) {
                *acc = one_lane(blocks, q, terms, start);
            }
        }
        if !rest.is_empty() {
            // The last bins in the first lanes of a block, the other partials kept as
            // they are (a select, so whatever the padding's terms are).
            let done = blocks.len() * BLOCK;
            let lane = f32x4::from([0.0, 1.0, 2.0, 3.0]);
            let real = lane.simd_lt(f32x4::splat(rest.len() as f32));
            let a = self.p.tail(done);
            if T::QUERY {
                query = real.select(query + terms.query(a), query);
            }
            for (acc, q) in acc.iter_mut().zip(self.qs) {
                for (s, t) in acc.iter_mut().zip(terms.of(a, q.tail(done))) {
                    *s = real.select(*s + t, *s);
                }
            }
        }
        let query = if T::QUERY {
            combine(query.to_array())
        } else {
            0.0
        };
        (query, acc.map(|sums| sums.map(|s| combine(s.to_array()))))
    }
}

/// One lane's sums over the whole `blocks` of the query, for targets without SIMD
/// registers. Never inlined: the four calls would be four copies of the loop, and the C
/// firmware's flash (the C ABI built at opt-level 3) has no room for them.
#[inline(never)]
fn one_lane<const K: usize, Q: Stored, T: Terms<K>>(
    blocks: &[[f32; BLOCK]],
    q: Q,
    terms: T,
    start: f32,
) -> [f32x4; K] {
    let mut sums = [f32x4::splat(start); K];
    for (&a, b) in blocks.iter().zip(q.blocks()) {
        add_terms(&mut sums, terms.of(f32x4::from(a), b));
    }
    sums
}

/// Adds one block's terms to a lane's sums.
#[inline(always)]
fn add_terms<const K: usize>(sums: &mut [f32x4; K], terms: [f32x4; K]) {
    // (An index loop: the firmware's opt-level "s" unrolls it, a zip of arrays it kept.)
    for k in 0..K {
        sums[k] += terms[k];
    }
}

/// Adds bin `j`'s terms to their partials.
#[inline(always)]
fn add_bin<const K: usize>(partials: &mut [[f32; BLOCK]; K], j: usize, terms: [f32; K]) {
    for (s, t) in partials.iter_mut().zip(terms) {
        s[j % BLOCK] += t;
    }
}

/// A sum from its [`BLOCK`] partials.
fn combine([s0, s1, s2, s3]: [f32; BLOCK]) -> f32 {
    (s0 + s1) + (s2 + s3)
}

/// A stored vector as [`LaneSums`] reads it: full precision or quantised codes.
trait Stored: Copy {
    /// The whole blocks of [`BLOCK`] bins, in order.
    fn blocks(self) -> impl Iterator<Item = f32x4>;
    /// Bin `i`'s value, `None` past the last.
    fn value(self, i: usize) -> Option<f32>;
    /// The bins from `done` on (fewer than [`BLOCK`]) in the first lanes of a block, zeros
    /// after them.
    fn tail(self, done: usize) -> f32x4 {
        f32x4::from(core::array::from_fn(|i| {
            self.value(done + i).unwrap_or(0.0)
        }))
    }
    /// Every bin, in order.
    fn bins(self) -> impl Bins;
}

impl Stored for &[f32] {
    fn blocks(self) -> impl Iterator<Item = f32x4> {
        self.as_chunks::<BLOCK>()
            .0
            .iter()
            .map(|&block| f32x4::from(block))
    }
    fn value(self, i: usize) -> Option<f32> {
        self.get(i).copied()
    }
    fn bins(self) -> impl Bins {
        self.iter().copied()
    }
}

/// Quantised codes with their scale, read as their values.
#[derive(Clone, Copy)]
struct Codes<'a, C>(&'a [C], Affine);

impl<C: Copy> Stored for Codes<'_, C>
where
    f32: From<C>,
{
    /// The codes converted four at a time and scaled in the lanes, each value
    /// [`Affine::value`]'s (`min + step · code`, no fused multiply-add in either).
    fn blocks(self) -> impl Iterator<Item = f32x4> {
        let (min, step) = (f32x4::splat(self.1.min), f32x4::splat(self.1.step));
        let codes = self.0.as_chunks::<BLOCK>().0.iter();
        // (Each lane written out: at the firmware's opt-level "s" an array `map` stays a
        // loop through memory.)
        codes.map(move |&[c0, c1, c2, c3]| {
            let codes = [f32::from(c0), f32::from(c1), f32::from(c2), f32::from(c3)];
            min + step * f32x4::from(codes)
        })
    }
    fn value(self, i: usize) -> Option<f32> {
        self.0.get(i).map(|&c| self.1.value(f32::from(c)))
    }
    fn bins(self) -> impl Bins {
        decoded(self.0, self.1)
    }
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
        // Motyka's select is `f32::max` to the bit, NaN and signed zeros included, in the
        // block order written out: bin j to partial j mod 4, (s₀ + s₁) + (s₂ + s₃), and the
        // denominator Σ p + Σ q.
        let mut signed = p;
        signed[0] = -0.0;
        signed[1] = f32::NAN;
        let blocked = |terms: &mut dyn Iterator<Item = f32>| {
            let mut s = [0.0f32; 4];
            for (j, t) in terms.enumerate() {
                s[j % 4] += t;
            }
            (s[0] + s[1]) + (s[2] + s[3])
        };
        for q in qs.iter().chain([&signed, &p]) {
            for (a, b) in [(&p, q), (q, &p), (&signed, q), (q, &signed)] {
                let num = blocked(&mut a.iter().zip(b).map(|(&a, &b)| a.max(b)));
                let den = blocked(&mut a.iter().copied()) + blocked(&mut b.iter().copied());
                let expected = super::finite(if den > 0.0 { num / den } else { 0.5 });
                assert_eq!(Motyka.eval(a, b).to_bits(), expected.to_bits());
                let lanes = Motyka.between_lanes(a, [F32(b); LANES]);
                assert!(lanes.iter().all(|d| d.to_bits() == expected.to_bits()));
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

    /// Every length from 0 to 13 runs the lanes' blocks of four bins, the last bins of a
    /// block, or both; on random bins with ±0 and NaN every lane of
    /// [`Distance::between_lanes`] (full precision, u8 and u16 codes) is still
    /// [`Distance::between`] to the bit.
    #[test]
    fn lanes_of_every_length_equal_one_vector_distances_bit_for_bit() {
        use super::LANES;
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
        for len in 0..=N {
            for _ in 0..20 {
                let p: [f32; N] = core::array::from_fn(|_| bin());
                let mut qs = [[0.0f32; N]; LANES];
                qs.iter_mut().flatten().for_each(|x| *x = bin());
                let (mut c8, mut c16) = ([[0u8; N]; LANES], [[0u16; N]; LANES]);
                let mut s8 = [Affine::default(); LANES];
                let mut s16 = [Affine::default(); LANES];
                for j in 0..LANES {
                    s8[j] = u8::encode(&qs[j][..len], &mut c8[j][..len]);
                    s16[j] = u16::encode(&qs[j][..len], &mut c16[j][..len]);
                }
                let f32s: [Features<'_>; LANES] = core::array::from_fn(|j| F32(&qs[j][..len]));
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
                }
            }
        }
    }

    /// The functions summed over terms add bin j to partial sum j mod 4 and return
    /// (s₀ + s₁) + (s₂ + s₃), on every path: 2²⁴ and four ones sum to 2²⁴ in bin order
    /// (each 1 is lost against 2²⁴), but to 2²⁴ + 2 in blocks (s₀ = 2²⁴ + 1 rounds to 2²⁴,
    /// so does s₀ + s₁, and s₂ + s₃ = 2 is kept).
    #[test]
    fn sums_follow_the_block_order() {
        use super::LANES;
        use crate::learning::quantize::Features::F32;
        let big = 16_777_216.0f32; // 2²⁴
        let p = [big, 1.0, 1.0, 1.0, 1.0];
        let zero = [0.0f32; 5];
        let in_bin_order = p.iter().fold(0.0f32, |s, &x| s + x);
        assert_eq!(in_bin_order, big);
        // s₀ = 2²⁴ + 1 = 2²⁴, s₁ = s₂ = s₃ = 1: (2²⁴ + 1) + 2 = 2²⁴ + 2.
        let blocked = big + 2.0;
        assert_eq!(Manhattan.eval(&p, &zero), blocked);
        assert_eq!(
            Manhattan.between_lanes(&p, [F32(&zero); LANES]),
            [blocked; LANES]
        );
        // Motyka's denominator Σ p + Σ q, each in blocks: (2²⁴ + 2) + 0.
        assert_eq!(Motyka.eval(&p, &zero), 1.0);
        assert_eq!(Motyka.eval(&zero, &p), 1.0);
        assert_eq!(Sorensen.eval(&p, &zero), 1.0);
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
