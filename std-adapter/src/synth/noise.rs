//! Kinect-style depth noise (issue 3): the axial noise model of Nguyen, Izadi & Lovell,
//! "Modeling Kinect Sensor Noise for Improved 3D Reconstruction and Tracking" (3DIMPVT
//! 2012), σ(z) = 1.2 mm + 1.9 mm·(z − 0.4 m)², Gaussian along the viewing ray.

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// Standard deviation of the measured depth at true depth `z`, metres.
pub fn kinect_sigma(z: f32) -> f32 {
    0.0012 + 0.0019 * (z - 0.4) * (z - 0.4)
}

/// Adds Kinect axial noise to every finite depth of `depth`, drawing from `rng`.
pub fn add_kinect_noise<R: Rng + ?Sized>(depth: &mut [f32], rng: &mut R) {
    for z in depth.iter_mut().filter(|z| z.is_finite()) {
        let n: f32 = StandardNormal.sample(rng);
        *z += kinect_sigma(*z) * n;
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand::rngs::Xoshiro256PlusPlus;

    use super::*;

    #[test]
    fn sigma_follows_the_published_model() {
        assert!((kinect_sigma(0.4) - 0.0012).abs() < 1e-7);
        assert!((kinect_sigma(1.4) - 0.0031).abs() < 1e-7);
    }

    #[test]
    fn noise_has_the_model_spread_and_skips_empty_pixels() {
        let mut depth = vec![1.4f32; 20_000];
        depth[7] = f32::INFINITY;
        add_kinect_noise(&mut depth, &mut Xoshiro256PlusPlus::seed_from_u64(3));
        assert!(depth[7].is_infinite());
        let finite: Vec<f64> = depth
            .iter()
            .filter(|z| z.is_finite())
            .map(|&z| f64::from(z))
            .collect();
        let (mean, sd) = crate::eval::metrics::mean_std(&finite);
        assert!((mean - 1.4).abs() < 1e-4, "{mean}");
        assert!((sd - 0.0031).abs() < 1e-4, "{sd}");
    }
}
