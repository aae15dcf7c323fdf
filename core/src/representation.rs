//! The handcrafted descriptors as [`Representation`]s of an object view given as a slice of
//! points, ready to be members of an ensemble (paper §3.1–3.2). Each view is checked with
//! [`Cloud::new`] (non-empty, finite) before it is described.

use crate::{
    Cloud, Error, Point,
    descriptor::{
        esf,
        good::{self, GoodParams},
    },
    learning::learner::Representation,
};

/// GOOD (spec `descriptors.md` §1) as a representation: 3·n² values, each projection
/// normalised to sum 1.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Good {
    /// Bins per side and sign threshold.
    pub params: GoodParams,
}

impl Representation<[Point]> for Good {
    fn name(&self) -> &str {
        "good"
    }
    fn dim(&self) -> usize {
        good::len(self.params.bins)
    }
    fn describe(&mut self, view: &[Point], out: &mut [f32]) -> Result<(), Error> {
        good::describe(&Cloud::new(view)?, &self.params, out).map(|_| ())
    }
}

/// ESF (spec `descriptors.md` §2) as a representation: 640 values, PCL's normalisation.
/// Every view is described with the same seed, so equal clouds give equal vectors.
#[derive(Debug)]
pub struct Esf<'s> {
    /// Seed of the glibc-compatible `rand()` that draws the point triples.
    pub seed: u32,
    scratch: &'s mut [u32],
}

impl<'s> Esf<'s> {
    /// An ESF representation working in `scratch` (at least [`esf::SCRATCH_LEN`] words,
    /// the 64³ occupancy grid, 32 KiB).
    pub fn new(seed: u32, scratch: &'s mut [u32]) -> Result<Self, Error> {
        if scratch.len() < esf::SCRATCH_LEN {
            return Err(Error::BufferTooSmall {
                needed: esf::SCRATCH_LEN,
                got: scratch.len(),
            });
        }
        Ok(Esf { seed, scratch })
    }
}

impl Representation<[Point]> for Esf<'_> {
    fn name(&self) -> &str {
        "esf"
    }
    fn dim(&self) -> usize {
        esf::LEN
    }
    fn describe(&mut self, view: &[Point], out: &mut [f32]) -> Result<(), Error> {
        let got = out.len();
        let out: &mut [f32; esf::LEN] = out.try_into().map_err(|_| Error::DimensionMismatch {
            expected: esf::LEN,
            got,
        })?;
        esf::describe(&Cloud::new(view)?, self.seed, self.scratch, out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn good_representation_matches_the_descriptor() {
        let pts: std::vec::Vec<Point> = (0..200)
            .map(|i| {
                let t = i as f32 * 0.05;
                Point::xyz(0.1 * libm::cosf(t), 0.05 * libm::sinf(t), 0.002 * t)
            })
            .collect();
        let cloud = Cloud::new(&pts).unwrap();
        let mut rep = Good::default();
        assert_eq!(Representation::<[Point]>::dim(&rep), 243);
        let mut a = [0.0f32; 243];
        let mut b = [0.0f32; 243];
        rep.describe(&pts, &mut a).unwrap();
        good::describe(&cloud, &GoodParams::default(), &mut b).unwrap();
        assert_eq!(a, b);
        assert_eq!(Representation::<[Point]>::name(&rep), "good");

        let mut scratch = std::vec![0u32; esf::SCRATCH_LEN];
        assert!(Esf::new(1, &mut scratch[..10]).is_err());
        let mut rep = Esf::new(7, &mut scratch).unwrap();
        let mut a = std::vec![0.0f32; esf::LEN];
        rep.describe(&pts, &mut a).unwrap();
        assert!(rep.describe(&pts, &mut a[..5]).is_err());
        let mut scratch2 = std::vec![0u32; esf::SCRATCH_LEN];
        let mut b = [0.0f32; esf::LEN];
        esf::describe(&cloud, 7, &mut scratch2, &mut b).unwrap();
        assert_eq!(a.as_slice(), b.as_slice());
    }
}
