//! A boundary written in user code, swapped in through the builder's
//! `.boundary(...)` without touching any library crate.
//!
//! ```text
//! cargo run --release --example user_boundary
//! ```
//!
//! The boundary is a Lees-Edwards box written from its definition in
//! `PHYSICS.md` (the image above shifted in `x` by the accumulated strain
//! times `L_y`, the offset kept in `[-L_x/2, L_x/2)`, a streaming velocity
//! `gammadot y`): everything else, the minimum image, the wrap and the
//! streaming velocities, is the trait's default. Sheared side by side with
//! the library's `LeesEdwards` from the same disks, it gives the same time
//! series bit for bit: the check that the integrator reads the box only
//! through the trait.

use rheodisk::{
    Boundary, FireParams, HarmonicAttractive, OverlapDamping, Packing, Sample, Simulation, Thermo,
};
use serde::{Deserialize, Serialize};
use std::sync::{Arc, Mutex};

/// Lees-Edwards shear at rate `rate`, in user code.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
struct MyShearBox {
    lx: f64,
    ly: f64,
    rate: f64,
    strain: f64,
}

impl MyShearBox {
    /// The offset `strain L_y` wrapped into `[-L_x/2, L_x/2)`.
    fn wrapped(&self) -> f64 {
        let s = self.strain * self.ly;
        s - self.lx * (s / self.lx + 0.5).floor()
    }
}

impl Boundary for MyShearBox {
    fn lx(&self) -> f64 {
        self.lx
    }
    fn ly(&self) -> f64 {
        self.ly
    }
    fn shear_rate(&self) -> f64 {
        self.rate
    }
    fn strain(&self) -> f64 {
        self.strain
    }
    fn offset(&self) -> f64 {
        self.wrapped()
    }
    fn advance(&mut self, dt: f64) {
        self.strain += self.rate * dt;
    }
}

/// Records the samples where the caller can read them after the run.
struct Shared(Arc<Mutex<Thermo>>);

impl rheodisk::Observer for Shared {
    fn observe(&mut self, s: &rheodisk::Snapshot<'_>) {
        self.0.lock().unwrap().observe(s);
    }
}

fn main() {
    let packing = Packing::bidisperse(500, 1.4).phi(0.84).seed(3);
    let rate = 1e-2;
    let mut disks = packing.generate();
    let (lx, ly) = packing.box_lengths();
    let potential = HarmonicAttractive::new(2e-4).unwrap();
    rheodisk::integrate::fire::minimise(
        &mut disks,
        &rheodisk::Periodic::new(lx, ly).unwrap(),
        &potential,
        FireParams {
            force_tolerance: 1e-6,
            max_steps: 20_000,
            dt: 0.05,
        },
    )
    .unwrap();
    let shear = |mine: bool| -> Vec<Sample> {
        let thermo = Arc::new(Mutex::new(Thermo::default()));
        let b = Simulation::builder()
            .particles(disks.clone(), (lx, ly))
            .potential(potential)
            .damping(OverlapDamping { b: 2.0 })
            .dt(0.2)
            .sample_every_steps(50)
            .observe(Shared(thermo.clone()));
        let mut sim = if mine {
            b.boundary(MyShearBox {
                lx,
                ly,
                rate,
                strain: 0.0,
            })
            .build()
            .unwrap()
        } else {
            b.shear_rate(rate).build().unwrap()
        };
        sim.advance(5000, &mut |_| {}).unwrap();
        drop(sim); // and with it the observer's handle
        let thermo = Arc::try_unwrap(thermo).expect("the only handle left");
        thermo.into_inner().unwrap().samples
    };
    let (mine, library) = (shear(true), shear(false));
    let bits = |s: &[Sample]| -> Vec<[u64; 16]> {
        s.iter().map(|x| x.values().map(f64::to_bits)).collect()
    };
    assert_eq!(
        bits(&mine),
        bits(&library),
        "the user box and LeesEdwards differ"
    );
    let mean = |s: &[Sample]| s[50..].iter().map(|x| x.sigma).sum::<f64>() / (s.len() - 50) as f64;
    println!(
        "MyShearBox and LeesEdwards: {} samples, identical bits; sigma = {:.4e} (strain 2-10)",
        mine.len(),
        mean(&mine)
    );
}
