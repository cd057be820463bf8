//! A pair potential written in user code, vetted by rheodisk's harness and
//! sheared through the builder, without touching any library crate.
//!
//! ```text
//! cargo run --release --example user_potential
//! ```
//!
//! The potential, "Hookean with a cubic tail": harmonic (Hookean) repulsion
//! on overlap and an attractive tail of width `w d_ij` whose force is a
//! parabola in the gap, so the force is continuous everywhere and the tail
//! energy is a cubic. With `x = r / d_ij` and `t = x - 1`:
//!
//! ```text
//! V = eps [ (1 - x)^2 - w^2 / 3 ]                       x < 1
//! V = -(2 eps / w) [ w^3 / 6 - w t^2 / 2 + t^3 / 3 ]     1 <= x < 1 + w
//! V = 0                                                 x >= 1 + w
//! ```
//!
//! Force along `r_hat` on `i` (positive = repulsive, `-dV/dr`):
//! `(2 eps / d_ij)(1 - x)` on overlap, `-(2 eps / d_ij) t (w - t) / w` in the
//! tail (strongest, `-(eps / 2 d_ij) w`, at mid-tail), zero beyond. The well
//! depth is `eps w^2 / 3` at contact. `eps` is an energy, `w` dimensionless.
//! Compared with Eq. 1 of Irani et al. (`HarmonicAttractive { u }`, range
//! `2u`, depth `eps u^2`), the tail's force has no jump in slope in its
//! middle, only at its two ends.

use rheodisk::observe::block_average;
use rheodisk::potential::{PairEval, harness};
use rheodisk::{
    FireParams, HarmonicAttractive, OverlapDamping, Packing, PairPotential, Sample, Simulation,
};

/// Hookean repulsion with a cubic attractive tail of width `w d_ij`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct HookeanCubicTail {
    /// Tail width, a fraction of the contact distance (dimensionless, > 0).
    w: f64,
    /// Energy scale.
    eps: f64,
}

impl PairPotential for HookeanCubicTail {
    #[inline(always)]
    fn range(&self, d_ij: f64) -> f64 {
        (1.0 + self.w) * d_ij
    }

    #[inline(always)]
    fn eval(&self, r: f64, d_ij: f64) -> PairEval {
        let (w, eps) = (self.w, self.eps);
        let x = r / d_ij;
        if x < 1.0 {
            let s = 1.0 - x;
            PairEval {
                energy: eps * (s * s - w * w / 3.0),
                force: 2.0 * eps / d_ij * s,
            }
        } else if x < 1.0 + w {
            let t = x - 1.0;
            PairEval {
                energy: -2.0 * eps / w * (w * w * w / 6.0 - w * t * t / 2.0 + t * t * t / 3.0),
                force: -2.0 * eps / d_ij * t * (w - t) / w,
            }
        } else {
            PairEval {
                energy: 0.0,
                force: 0.0,
            }
        }
    }

    fn kinks(&self, d_ij: f64) -> Vec<f64> {
        vec![d_ij, (1.0 + self.w) * d_ij]
    }

    fn stiffness(&self, d_ij: f64) -> f64 {
        // |d force / d r|: 2 eps / d^2 on overlap, at most 2 eps / d^2 in the tail.
        2.0 * self.eps / (d_ij * d_ij)
    }
}

/// The same potential with a deliberate bug (the tail force is 10 % too
/// weak), to show that the harness notices.
#[derive(Debug, Clone, Copy)]
struct WeakTail(HookeanCubicTail);

impl PairPotential for WeakTail {
    fn range(&self, d_ij: f64) -> f64 {
        self.0.range(d_ij)
    }
    fn eval(&self, r: f64, d_ij: f64) -> PairEval {
        let mut e = self.0.eval(r, d_ij);
        if r > d_ij {
            e.force *= 0.9;
        }
        e
    }
    fn kinks(&self, d_ij: f64) -> Vec<f64> {
        self.0.kinks(d_ij)
    }
    fn stiffness(&self, d_ij: f64) -> f64 {
        self.0.stiffness(d_ij)
    }
}

/// Shears `potential` at phi = 0.82, N = 400, gammadot = 1e-2 through a
/// transient of strain 1 and a window of strain 4; returns sigma and its error.
fn shear<P: PairPotential + 'static>(potential: P) -> (f64, f64, f64) {
    let rate = 1e-2;
    let mut sim = Simulation::builder()
        .packing(Packing::bidisperse(400, 1.4).phi(0.82).seed(1))
        .potential(potential)
        .damping(OverlapDamping { b: 2.0 })
        .shear_rate(rate)
        .relax(Some(FireParams::default()))
        .sample_every_steps(10)
        .build()
        .expect("the builder accepts any PairPotential");
    sim.run_for_strain(1.0).expect("transient");
    let mut samples = Vec::new();
    let steps = (4.0 / (rate * sim.dt())).round() as u64;
    sim.advance(steps, &mut |s| samples.push(Sample::from_snapshot(s)))
        .expect("window");
    let sigma: Vec<f64> = samples.iter().map(|s| s.sigma).collect();
    let z: Vec<f64> = samples.iter().map(|s| s.z).collect();
    let est = block_average(&sigma, 10).expect("enough samples");
    (
        est.mean,
        est.err,
        block_average(&z, 10).expect("enough samples").mean,
    )
}

fn main() {
    let pot = HookeanCubicTail { w: 0.02, eps: 1.0 };

    // 1. The harness: force = -dV/dr, continuity at the kinks, clean cutoff,
    //    for the three contact distances of the 1 : 1.4 mixture.
    let report = harness::check_potential(&pot, &[1.0, 1.2, 1.4])
        .expect("HookeanCubicTail passes the potential harness");
    println!(
        "harness: {:?} passes ({} gradient points, {} kinks checked)",
        pot, report.gradient_points, report.kinks
    );
    match harness::check_potential(&WeakTail(pot), &[1.0]) {
        Ok(_) => panic!("the harness missed a 10 % force error"),
        Err(e) => println!("harness on a deliberately broken copy: {e}"),
    }

    // 2. A short sheared run through the builder, next to the built-in Eq. 1
    //    potential with the same range (2u = w).
    let (s, e, z) = shear(pot);
    println!("HookeanCubicTail(w = 0.02):  sigma = {s:.4e} +- {e:.1e}, z = {z:.3}");
    let (s, e, z) = shear(HarmonicAttractive::new(0.01).expect("valid u"));
    println!("HarmonicAttractive(u = 0.01): sigma = {s:.4e} +- {e:.1e}, z = {z:.3}");
}
