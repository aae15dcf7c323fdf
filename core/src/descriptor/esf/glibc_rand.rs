//! A bit-exact re-implementation of glibc's `srand`/`rand` (the default `TYPE_3` additive
//! feedback generator), so that ESF can draw exactly the triangles PCL 1.13 draws for a given
//! seed (`../shared/spec/descriptors.md` §2.2, §2.5).
//!
//! The generator, restated from the spec: r₀ = seed (1 if the seed is 0);
//! rᵢ = 16807·rᵢ₋₁ mod (2³¹ − 1) for i = 1..30, computed with Schrage's method on signed
//! 32-bit words; r₃₁..r₃₃ = r₀..r₂; afterwards rᵢ = rᵢ₋₃₁ + rᵢ₋₃ (mod 2³²). The first 310
//! values of the recurrence are discarded and every output is rᵢ >> 1, a number in
//! 0..=`RAND_MAX`.

/// The largest value [`GlibcRand::rand`] returns (glibc's `RAND_MAX`, 2³¹ − 1).
pub const RAND_MAX: u32 = 0x7fff_ffff;

/// Degree of the feedback polynomial: the number of state words.
const DEGREE: usize = 31;
/// Separation of the two taps: rᵢ = rᵢ₋₃₁ + rᵢ₋₃.
const SEPARATION: usize = 3;
/// Outputs glibc throws away after seeding (10 × degree).
const DISCARD: usize = 310;

/// glibc's `rand()` state after `srand(seed)`. Deterministic, `Copy`, 136 bytes.
///
/// The values are made a round of 31 at a time (slots 0..31 in order, each from the slot
/// three before it, which in slots 0..3 is of the same round): the same sequence as one at a
/// time, with no `mod 31` per value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GlibcRand {
    /// The last 31 values of the recurrence in slots 0..31, rᵢ in slot `i mod 31`; slot 31
    /// is unused (it lets the cursor be masked into the ring).
    ring: [u32; DEGREE + 1],
    /// The slot of the next value to hand out; 31 when the round is used up.
    cursor: usize,
}

impl GlibcRand {
    /// The generator after `srand(seed)`; its first [`rand`](Self::rand) equals glibc's first
    /// `rand()`.
    pub fn new(seed: u32) -> Self {
        let mut ring = [0u32; DEGREE + 1];
        // glibc stores the seed in a signed 32-bit word and runs Schrage's method on it.
        let mut word: i64 = if seed == 0 { 1 } else { i64::from(seed as i32) };
        let mut slots = ring.iter_mut().take(DEGREE);
        if let Some(first) = slots.next() {
            *first = word as u32;
        }
        for slot in slots {
            let hi = word / 127_773;
            let lo = word % 127_773;
            word = 16_807 * lo - 2_836 * hi;
            if word < 0 {
                word += 2_147_483_647;
            }
            *slot = word as u32;
        }
        // r₃₁..r₃₃ = r₀..r₂ occupy the ring slots 0..2 unchanged, so the recurrence resumes at
        // i = 34, slot 3. The 310 discarded values are the rest of that round and `rest` more:
        // whole rounds, then the first slots of the round whose later slots come out first.
        let mut rng = GlibcRand { ring, cursor: 0 };
        rng.produce(SEPARATION);
        let rest = DISCARD - (DEGREE - SEPARATION);
        for _ in 0..=rest / DEGREE {
            rng.produce(0);
        }
        rng.cursor = rest % DEGREE;
        rng
    }

    /// Produces the values of slots `from..31` of a round, rᵢ = rᵢ₋₃₁ + rᵢ₋₃, and hands
    /// them out next.
    fn produce(&mut self, from: usize) {
        for slot in from..DEGREE {
            let tap = (slot + DEGREE - SEPARATION) % DEGREE;
            self.ring[slot] = self.ring[slot].wrapping_add(self.ring[tap]);
        }
        self.cursor = from;
    }

    /// The next value of the recurrence.
    fn step(&mut self) -> u32 {
        if self.cursor >= DEGREE {
            self.produce(0);
        }
        let value = self.ring[self.cursor & DEGREE];
        self.cursor += 1;
        value
    }

    /// The next `rand()` value, in 0..=[`RAND_MAX`].
    pub fn rand(&mut self) -> u32 {
        self.step() >> 1
    }

    /// `rand() % n` as C computes it for an unsigned `n` (PCL's index draw).
    pub fn below(&mut self, n: &Modulus) -> usize {
        n.rem(self.rand())
    }
}

/// A divisor prepared for fast exact remainders of 31-bit values (Lemire's "fastmod":
/// two multiplications instead of a hardware division).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Modulus {
    /// The divisor, if below 2³²; `None` for larger divisors, which leave every `rand()`
    /// value unchanged.
    small: Option<(u32, u64)>,
}

impl Modulus {
    /// Prepares division by `n`; `None` for `n == 0`.
    pub fn new(n: usize) -> Option<Self> {
        match u32::try_from(n) {
            Ok(0) => None,
            Ok(d) => Some(Modulus {
                // For d = 1 the magic wraps to 0, which still yields a % 1 = 0.
                small: Some((d, (u64::MAX / u64::from(d)).wrapping_add(1))),
            }),
            Err(_) => Some(Modulus { small: None }),
        }
    }

    /// `a % n`.
    pub fn rem(&self, a: u32) -> usize {
        match self.small {
            Some((d, m)) => {
                let low = m.wrapping_mul(u64::from(a));
                ((u128::from(low) * u128::from(d)) >> 64) as usize
            }
            None => a as usize,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// First five outputs and the 1001st, printed by glibc 2.36 (`srand(s); rand()…`) with
    /// `scripts/references/glibc_rand.c` (`scripts/references/run.sh`).
    #[test]
    fn matches_glibc_sequences() {
        let cases: [(u32, [u32; 5], u32); 5] = [
            (
                1_704_067_200,
                [
                    210_605_187,
                    807_048_324,
                    1_478_550_092,
                    1_558_158_420,
                    1_595_864_916,
                ],
                1_718_510_291,
            ),
            (
                0,
                [
                    1_804_289_383,
                    846_930_886,
                    1_681_692_777,
                    1_714_636_915,
                    1_957_747_793,
                ],
                981_914_693,
            ),
            (
                1,
                [
                    1_804_289_383,
                    846_930_886,
                    1_681_692_777,
                    1_714_636_915,
                    1_957_747_793,
                ],
                981_914_693,
            ),
            (
                42,
                [
                    71_876_166,
                    708_592_740,
                    1_483_128_881,
                    907_283_241,
                    442_951_012,
                ],
                1_963_050_744,
            ),
            (
                u32::MAX,
                [
                    254_925_627,
                    1_205_188_300,
                    366_127_624,
                    1_401_405_153,
                    76_053_476,
                ],
                1_216_673_817,
            ),
        ];
        for (seed, first, thousand_and_first) in cases {
            let mut rng = GlibcRand::new(seed);
            let got: [u32; 5] = core::array::from_fn(|_| rng.rand());
            assert_eq!(got, first, "seed {seed}");
            for _ in 5..1000 {
                assert!(rng.rand() <= RAND_MAX);
            }
            assert_eq!(rng.rand(), thousand_and_first, "seed {seed}");
        }
    }

    #[test]
    fn below_is_rand_mod_n() {
        let mut a = GlibcRand::new(7);
        let mut b = GlibcRand::new(7);
        for n in (1..300usize).chain([13_704, 65_537, 1 << 31, u32::MAX as usize, usize::MAX]) {
            let m = Modulus::new(n).unwrap();
            assert_eq!(a.below(&m), b.rand() as usize % n, "n = {n}");
        }
        assert_eq!(Modulus::new(0), None);
        // The remainder is exact for every 32-bit dividend, not just rand()'s 31 bits.
        for d in [1u32, 3, 7, 10, 641, 13_704, 1 << 31, u32::MAX] {
            let m = Modulus::new(d as usize).unwrap();
            for a in [0u32, 1, d - 1, d, d.wrapping_add(1), RAND_MAX, u32::MAX] {
                assert_eq!(m.rem(a), (a % d) as usize, "{a} % {d}");
            }
        }
    }
}
