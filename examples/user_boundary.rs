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
//! `gammadot y`): geometry only. It says that it shears (`Motion::Shear`)
//! and how to move to a strain and a rate; everything else, the minimum
//! image, the wrap and the streaming velocities, is the trait's default.
//! How it moves in time is the drive's: a protocol of stages, each a
//! `Drive` set through `Dynamics::set_drive`, runs on it as on the
//! library's `LeesEdwards` (here a rate, another rate, an oscillation and
//! a stress held by the box's inertia). Sheared side by side with
//! `LeesEdwards` from the same disks, it gives the same time series bit for
//! bit through every stage: the check that the integrator and the drive
//! read the box only through the trait.

use rheodisk::boundary::Drive;
use rheodisk::{
    Boundary, FireParams, HarmonicAttractive, Motion, OverlapDamping, Packing, Sample, Simulation,
    Thermo,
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
    fn motion(&self) -> Motion {
        Motion::Shear
    }
    fn shear_to(&mut self, strain: f64) {
        self.strain = strain;
    }
    fn set_shear_rate(&mut self, rate: f64) {
        self.rate = rate;
    }
}

/// Records the samples where the caller can read them after the run.
struct Shared(Arc<Mutex<Thermo>>);

impl rheodisk::Observer for Shared {
    fn observe(&mut self, s: &rheodisk::Snapshot<'_>) {
        self.0.lock().unwrap().observe(s);
    }
}

pub fn main() {
    let packing = Packing::bidisperse(500, 1.4).phi(0.84).seed(3);
    let rate = 1e-2;
    let (amplitude, period) = (0.01, 200.0);
    let stages = [
        (Drive::Rate(rate), 2500),
        (Drive::Rate(3e-3), 2500),
        (
            Drive::Oscillatory {
                amplitude,
                omega: std::f64::consts::TAU / period,
            },
            1000,
        ),
        (
            Drive::Stress {
                sigma0: 1e-3,
                inertia: 2.0,
                from_rest: false,
            },
            1000,
        ),
    ];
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
        // The protocol: each stage a drive, then its steps.
        for (drive, steps) in stages {
            sim.dynamics_mut().set_drive(drive).unwrap();
            sim.advance(steps, &mut |_| {}).unwrap();
        }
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
    let mean = |s: &[Sample]| s.iter().map(|x| x.sigma).sum::<f64>() / s.len() as f64;
    println!(
        "MyShearBox and LeesEdwards through 4 stages: {} samples, identical bits; sigma = {:.4e} (strain 2-5 at 1e-2), {:.4e} (strain 5.5-6.5 at 3e-3); strain {:.4} at the end of the stress stage",
        mine.len(),
        mean(&mine[20..50]),
        mean(&mine[70..100]),
        mine[mine.len() - 1].strain
    );
}
