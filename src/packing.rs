//! Random bidisperse initial packings.

use crate::config::ConfigError;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rheodisk_boundary::Vec2;
use rheodisk_integrate::Particles;

/// Largest large-to-small diameter ratio of a packing.
pub const MAX_SIZE_RATIO: f64 = 10.0;

/// A recipe for a random packing: `n` disks, a fraction `small_fraction` of
/// diameter 1 and the rest of diameter `size_ratio`, at uniformly random
/// positions in a box of aspect `L_y / L_x = aspect` sized for packing
/// fraction `phi`. Deterministic for a given seed.
#[derive(Debug, Clone, Copy, PartialEq)]
#[must_use]
pub struct Packing {
    /// Number of disks.
    pub n: usize,
    /// Large-to-small diameter ratio.
    pub size_ratio: f64,
    /// Fraction of small disks.
    pub small_fraction: f64,
    /// Packing fraction.
    pub phi: f64,
    /// `L_y / L_x`.
    pub aspect: f64,
    /// RNG seed.
    pub seed: u64,
}

impl Packing {
    /// A 50:50 mixture of `n` disks with diameters 1 and `size_ratio`, at
    /// `phi = 0.82`, square box, seed 1.
    pub fn bidisperse(n: usize, size_ratio: f64) -> Self {
        Self {
            n,
            size_ratio,
            small_fraction: 0.5,
            phi: 0.82,
            aspect: 1.0,
            seed: 1,
        }
    }

    /// Sets the packing fraction.
    pub fn phi(self, phi: f64) -> Self {
        Self { phi, ..self }
    }

    /// Sets the seed.
    pub fn seed(self, seed: u64) -> Self {
        Self { seed, ..self }
    }

    /// Sets the box aspect ratio `L_y / L_x`.
    pub fn aspect(self, aspect: f64) -> Self {
        Self { aspect, ..self }
    }

    /// Diameters: the first `round(n small_fraction)` small, the rest large.
    pub fn diameters(&self) -> Vec<f64> {
        let n_small = (self.n as f64 * self.small_fraction).round() as usize;
        (0..self.n)
            .map(|i| if i < n_small { 1.0 } else { self.size_ratio })
            .collect()
    }

    /// Box lengths `(L_x, L_y)` for the packing fraction.
    pub fn box_lengths(&self) -> (f64, f64) {
        let disk_area: f64 = self
            .diameters()
            .iter()
            .map(|d| std::f64::consts::FRAC_PI_4 * d * d)
            .sum();
        let area = disk_area / self.phi;
        let lx = (area / self.aspect).sqrt();
        (lx, lx * self.aspect)
    }

    /// Checks the recipe, naming the run-file field of a bad value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        use ConfigError as E;
        if self.n < 2 {
            return Err(E::out_of_range(
                "system.n",
                self.n as f64,
                "an integer >= 2",
            ));
        }
        if !(self.phi > 0.0 && self.phi <= 1.2) {
            return Err(E::out_of_range("system.phi", self.phi, "0 < phi <= 1.2"));
        }
        if !(self.size_ratio >= 1.0 && self.size_ratio <= MAX_SIZE_RATIO) {
            return Err(E::out_of_range(
                "system.size_ratio",
                self.size_ratio,
                format!(
                    "1 <= size_ratio <= {MAX_SIZE_RATIO} (the stiffness and the list's cells are set by the small disks and the large ones; the study's mixture is 1.4)"
                ),
            ));
        }
        if !(0.0..=1.0).contains(&self.small_fraction) {
            return Err(E::out_of_range(
                "system.small_fraction",
                self.small_fraction,
                "0 <= fraction <= 1",
            ));
        }
        if !(self.aspect.is_finite() && self.aspect > 0.0) {
            return Err(E::out_of_range(
                "system.aspect",
                self.aspect,
                "finite and > 0",
            ));
        }
        Ok(())
    }

    /// The disks at random positions, at rest.
    pub fn generate(&self) -> Particles {
        let (lx, ly) = self.box_lengths();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(self.seed);
        let pos = (0..self.n)
            .map(|_| Vec2::new(rng.random::<f64>() * lx, rng.random::<f64>() * ly))
            .collect();
        Particles::at_rest(pos, self.diameters())
    }
}
