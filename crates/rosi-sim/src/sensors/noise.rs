//! Seeded Gaussian noise.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_distr::{Distribution, StandardNormal};

/// A reproducible source of Gaussian noise: a ChaCha8 stream of the run's seed.
#[derive(Debug, Clone)]
pub(crate) struct Noise {
    rng: ChaCha8Rng,
}

impl Noise {
    /// The noise of stream `stream` (one per sensor) of `seed`.
    pub(crate) fn new(seed: u64, stream: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(stream);
        Self { rng }
    }

    /// A sample of a zero-mean normal of standard deviation `sigma`.
    pub(crate) fn gaussian(&mut self, sigma: f64) -> f64 {
        if sigma == 0.0 {
            return 0.0;
        }
        let z: f64 = StandardNormal.sample(&mut self.rng);
        sigma * z
    }

    /// A vector of three independent samples.
    pub(crate) fn gaussian3(&mut self, sigma: f64) -> nalgebra::Vector3<f64> {
        nalgebra::Vector3::new(
            self.gaussian(sigma),
            self.gaussian(sigma),
            self.gaussian(sigma),
        )
    }
}
