//! The thermostats against exact results: the Maxwell-Boltzmann velocities
//! of an ideal gas (Langevin and DPD), the moments of an ideal gas under
//! Lees-Edwards shear with a Langevin thermostat on the peculiar velocities,
//! DPD's momentum conservation, determinism across threads and resumes, and
//! the configurational temperature against finite differences and against
//! the kinetic temperature of a thermalised fluid.

use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rheodisk_boundary::{Boundary, LeesEdwards, Periodic, Vec2};
use rheodisk_integrate::thermostat::{Thermostat, configurational_sums, kinetic_temperature};
use rheodisk_integrate::{Dpd, Integrator, Langevin, NoDamping, Particles, Scheme, State};
use rheodisk_potential::{HarmonicAttractive, Hertzian, PairEval, PairPotential};
use std::sync::Arc;

/// No force at all, with an interaction range `reach d_ij` (what a DPD
/// thermostat's default cutoff follows): an ideal gas.
#[derive(Debug, Clone, Copy)]
struct Ghost {
    reach: f64,
}

impl PairPotential for Ghost {
    fn range(&self, d_ij: f64) -> f64 {
        self.reach * d_ij
    }
    fn eval(&self, _r: f64, _d_ij: f64) -> PairEval {
        PairEval {
            energy: 0.0,
            force: 0.0,
        }
    }
    fn stiffness(&self, _d_ij: f64) -> f64 {
        0.0
    }
}

/// `n` unit disks at uniform random positions in a square box of side `l`,
/// with peculiar velocities uniform in `[-v, v)^2`.
fn gas(n: usize, l: f64, v: f64, seed: u64) -> Particles {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let pos = (0..n)
        .map(|_| Vec2::new(rng.random::<f64>() * l, rng.random::<f64>() * l))
        .collect();
    let mut p = Particles::at_rest(pos, vec![1.0; n]);
    if v > 0.0 {
        for c in &mut p.vel {
            *c = Vec2::new(rng.random_range(-v..v), rng.random_range(-v..v));
        }
    }
    p
}

/// A bidisperse packing (diameters 1 and 1.4) at packing fraction `phi`,
/// random positions, at rest; the box side.
fn packing(n: usize, phi: f64, seed: u64) -> (Particles, f64) {
    let diameter: Vec<f64> = (0..n).map(|i| [1.0, 1.4][i % 2]).collect();
    let area: f64 = diameter
        .iter()
        .map(|d| std::f64::consts::FRAC_PI_4 * d * d)
        .sum();
    let l = (area / phi).sqrt();
    let mut p = gas(n, l, 0.0, seed);
    p.diameter = diameter;
    (p, l)
}

fn state<B>(particles: Particles, boundary: B) -> State<B> {
    State {
        particles,
        force: Vec::new(),
        boundary,
        drive: Default::default(),
        step: 0,
        time: 0.0,
        ledger: None,
    }
}

fn engine<P: PairPotential, B: Boundary>(
    potential: P,
    dt: f64,
    st: State<B>,
    thermostat: impl Thermostat + 'static,
) -> Integrator<P, NoDamping, B> {
    Integrator::new(potential, NoDamping, Scheme::VelocityVerlet, dt, 0.4, st)
        .unwrap()
        .with_thermostat(Some(Arc::new(thermostat)))
        .unwrap()
}

/// Mean and standard error of (independent) samples.
fn mean_err(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

/// Kurtosis `<x^4> / <x^2>^2` of zero-mean values.
fn kurtosis(x: &[f64]) -> f64 {
    let n = x.len() as f64;
    let m2 = x.iter().map(|v| v * v).sum::<f64>() / n;
    let m4 = x.iter().map(|v| v.powi(4)).sum::<f64>() / n;
    m4 / (m2 * m2)
}

#[test]
fn langevin_gives_an_ideal_gas_maxwell_boltzmann_velocities() {
    let t = 0.5;
    let st = state(gas(400, 20.0, 0.0, 1), Periodic::new(20.0, 20.0).unwrap());
    let thermostat = Langevin {
        temperature: t,
        friction: 1.0,
        seed: 7,
    };
    let mut e = engine(Ghost { reach: 1.0 }, 0.05, st, thermostat);
    // From rest: 10 relaxation times, then a sample every 2 (the kinetic
    // energy decorrelates as exp(-2 friction t): e^-4 between samples).
    e.run(200, false).unwrap();
    let (mut temps, mut cx) = (Vec::new(), Vec::new());
    for _ in 0..300 {
        e.run(40, false).unwrap();
        temps.push(kinetic_temperature(&e.state().particles));
        cx.extend(e.state().particles.vel.iter().map(|c| c.x));
    }
    let (m, err) = mean_err(&temps);
    let k = kurtosis(&cx);
    eprintln!(
        "Langevin ideal gas: T_kin / T = {:.5} +- {:.5}, kurtosis(c_x) = {k:.4}",
        m / t,
        err / t
    );
    assert!((m - t).abs() < 4.0 * err, "T_kin = {m} +- {err}, T = {t}");
    assert!(err < 0.01 * t, "too few samples: error {err}");
    // 120000 values: the kurtosis' error is about sqrt(24 / n) = 0.014.
    assert!((k - 3.0).abs() < 0.08, "kurtosis {k}");
}

#[test]
fn langevin_under_shear_thermalises_the_peculiar_velocities() {
    // Ideal gas with Lees-Edwards shear: dc/dt = -gammadot c_y x_hat
    // - friction c + noise. Steady moments: <c_y^2> = T,
    // <c_x c_y> = -gammadot T / (2 friction),
    // <c_x^2> = T (1 + gammadot^2 / (2 friction^2)); the lab velocity's
    // mean profile is gammadot y.
    let (t, zeta, rate, l) = (0.5, 1.0, 0.4, 20.0);
    let st = state(gas(400, l, 0.0, 2), LeesEdwards::new(l, l, rate).unwrap());
    let thermostat = Langevin {
        temperature: t,
        friction: zeta,
        seed: 11,
    };
    let mut e = engine(Ghost { reach: 1.0 }, 0.02, st, thermostat);
    e.run(500, false).unwrap();
    const SLABS: usize = 8;
    let (mut xx, mut yy, mut xy) = (Vec::new(), Vec::new(), Vec::new());
    let mut slab_means: Vec<Vec<f64>> = vec![Vec::new(); SLABS];
    for _ in 0..300 {
        e.run(100, false).unwrap();
        let p = &e.state().particles;
        let n = p.len() as f64;
        xx.push(p.vel.iter().map(|c| c.x * c.x).sum::<f64>() / n);
        yy.push(p.vel.iter().map(|c| c.y * c.y).sum::<f64>() / n);
        xy.push(p.vel.iter().map(|c| c.x * c.y).sum::<f64>() / n);
        let mut sum = [0.0; SLABS];
        let mut count = [0usize; SLABS];
        for (r, c) in p.pos.iter().zip(&p.vel) {
            let k = ((r.y / l * SLABS as f64) as usize).min(SLABS - 1);
            // The lab velocity.
            sum[k] += c.x + rate * r.y;
            count[k] += 1;
        }
        for k in 0..SLABS {
            if count[k] > 0 {
                slab_means[k].push(sum[k] / count[k] as f64);
            }
        }
    }
    let (mxx, exx) = mean_err(&xx);
    let (myy, eyy) = mean_err(&yy);
    let (mxy, exy) = mean_err(&xy);
    let want_xx = t * (1.0 + rate * rate / (2.0 * zeta * zeta));
    let want_xy = -rate * t / (2.0 * zeta);
    eprintln!(
        "Langevin sheared gas: <cy^2>/T = {:.4} +- {:.4}, <cx^2>/want = {:.4} +- {:.4}, <cxcy>/want = {:.4} +- {:.4}",
        myy / t,
        eyy / t,
        mxx / want_xx,
        exx / want_xx,
        mxy / want_xy,
        exy / want_xy.abs()
    );
    // The splitting's error is O(gammadot dt) = 8e-3 relative: 4 errors plus it.
    let slack = rate * 0.02 * t;
    assert!((myy - t).abs() < 4.0 * eyy + slack, "<c_y^2> = {myy}");
    assert!((mxx - want_xx).abs() < 4.0 * exx + slack, "<c_x^2> = {mxx}");
    assert!(
        (mxy - want_xy).abs() < 4.0 * exy + slack,
        "<c_x c_y> = {mxy}"
    );
    // The sheared gas is hotter than T in x by 8 %: the test sees it.
    assert!(mxx - t > 8.0 * exx, "no viscous heating seen");
    // The mean lab profile: gammadot y at each slab's centre.
    let mut fit = (0.0, 0.0);
    for (k, m) in slab_means.iter().enumerate() {
        let y = (k as f64 + 0.5) * l / SLABS as f64;
        let (v, err) = mean_err(m);
        eprintln!(
            "slab {k}: y = {y:.2}, v_x = {v:.4} +- {err:.4}, gammadot y = {:.4}",
            rate * y
        );
        // (The scatter of the disks' y about the slab's centre is part of
        // the sample-to-sample error.)
        assert!(
            (v - rate * y).abs() < 5.0 * err,
            "slab {k}: v_x = {v} +- {err}, want {}",
            rate * y
        );
        let dy = y - 0.5 * l;
        fit.0 += dy * v;
        fit.1 += dy * dy;
    }
    let slope = fit.0 / fit.1;
    eprintln!("profile slope {slope:.5} (gammadot {rate})");
    assert!((slope / rate - 1.0).abs() < 0.03, "slope {slope}");
}

fn momentum(p: &Particles) -> (Vec2, f64) {
    let m = p.momentum();
    let scale: f64 = p.vel.iter().zip(&p.mass).map(|(c, m)| m * c.norm()).sum();
    (m, scale)
}

#[test]
fn dpd_conserves_momentum_and_thermalises_an_ideal_gas() {
    let t = 0.5;
    // Density 1, cutoff 1.5: about 7 disks within a disk's cutoff.
    let st = state(gas(400, 20.0, 1.5, 3), Periodic::new(20.0, 20.0).unwrap());
    let thermostat = Dpd {
        temperature: t,
        friction: 2.0,
        cutoff: None,
        seed: 5,
    };
    let mut e = engine(Ghost { reach: 1.5 }, 0.05, st, thermostat);
    let (p0, scale) = momentum(&e.state().particles);
    e.run(400, false).unwrap();
    let mut temps = Vec::new();
    let mut cx = Vec::new();
    let mut drift: f64 = 0.0;
    for _ in 0..200 {
        e.run(40, false).unwrap();
        let p = &e.state().particles;
        temps.push(kinetic_temperature(p));
        let mean = p.momentum() / p.len() as f64;
        cx.extend(p.vel.iter().map(|c| c.x - mean.x));
        drift = drift.max((p.momentum() - p0).norm() / scale);
    }
    let (m, err) = mean_err(&temps);
    let k = kurtosis(&cx);
    eprintln!(
        "DPD ideal gas: momentum drift {drift:.2e} (relative to sum m|c|), T_kin / T = {:.5} +- {:.5}, kurtosis {k:.4}",
        m / t,
        err / t
    );
    assert!(drift < 1e-12, "momentum drift {drift}");
    assert!(p0.norm() > 1.0, "the test starts with a net momentum");
    assert!((m - t).abs() < 4.0 * err, "T_kin = {m} +- {err}");
    assert!((k - 3.0).abs() < 0.1, "kurtosis {k}");
}

#[test]
fn dpd_conserves_momentum_in_a_sheared_dense_packing() {
    let (p, l) = packing(600, 0.84, 4);
    let st = state(p, LeesEdwards::new(l, l, 1e-2).unwrap());
    let thermostat = Dpd {
        temperature: 1e-3,
        friction: 1.0,
        cutoff: None,
        seed: 9,
    };
    let mut e = engine(HarmonicAttractive::new(0.02).unwrap(), 0.05, st, thermostat);
    e.run(50, false).unwrap();
    let (p0, scale) = momentum(&e.state().particles);
    e.run(1000, false).unwrap();
    let p1 = e.state().particles.momentum();
    let drift = (p1 - p0).norm() / scale;
    eprintln!("DPD sheared packing: momentum drift {drift:.2e} over 1000 steps");
    assert!(drift < 1e-12, "momentum drift {drift}");
}

type Sheared = Integrator<HarmonicAttractive, NoDamping, LeesEdwards>;

fn sheared_packing(thermostat: Arc<dyn Thermostat>, n: usize) -> Sheared {
    let (p, l) = packing(n, 0.82, 6);
    let st = state(p, LeesEdwards::new(l, l, 1e-2).unwrap());
    Integrator::new(
        HarmonicAttractive::new(2e-3).unwrap(),
        NoDamping,
        Scheme::VelocityVerlet,
        0.05,
        0.4,
        st,
    )
    .unwrap()
    .with_thermostat(Some(thermostat))
    .unwrap()
}

fn thermostats() -> [Arc<dyn Thermostat>; 2] {
    [
        Arc::new(Langevin {
            temperature: 1e-3,
            friction: 0.5,
            seed: 1,
        }),
        Arc::new(Dpd {
            temperature: 1e-3,
            friction: 1.0,
            cutoff: Some(0.9),
            seed: 1,
        }),
    ]
}

#[test]
fn thermostats_give_the_same_bits_on_one_and_two_threads() {
    for t in thermostats() {
        // Enough disks for several stripes, so two threads share the steps.
        let mut one = sheared_packing(t.clone(), 2400);
        let mut two = one.clone().with_threads(2).unwrap();
        one.run(150, true).unwrap();
        two.run(150, true).unwrap();
        assert!(
            one.state() == two.state(),
            "{t:?}: other bits on two threads"
        );
        assert!(one.pair_sums() == two.pair_sums(), "{t:?}: other pair sums");
        assert!(one.state().particles.vel.iter().any(|c| c.norm() > 0.0));
    }
}

#[test]
fn a_resumed_thermostatted_run_gives_the_same_bits() {
    for t in thermostats() {
        let mut whole = sheared_packing(t.clone(), 500);
        let mut first = whole.clone();
        // Across the re-sort at step 2000.
        whole.run(2100, false).unwrap();
        first.run(1950, false).unwrap();
        let saved = first.into_state();
        let mut resumed = Integrator::new(
            HarmonicAttractive::new(2e-3).unwrap(),
            NoDamping,
            Scheme::VelocityVerlet,
            0.05,
            0.4,
            saved,
        )
        .unwrap()
        .with_thermostat(Some(t.clone()))
        .unwrap();
        resumed.run(150, false).unwrap();
        assert!(
            whole.state() == resumed.state(),
            "{t:?}: a resumed run differs"
        );
    }
}

/// The configurational sums against finite differences: `lap_i U = -div_i F_i`
/// by central differences of the force on `i`, on random configurations of
/// both shipped potentials (all pairs, sheared box).
#[test]
fn configurational_laplacian_matches_finite_differences() {
    fn check<P: PairPotential>(pot: P, label: &str) {
        let (p, l) = packing(80, 0.85, 8);
        let b = LeesEdwards::at_strain(l, l, 1e-2, 0.3).unwrap();
        let n = p.len();
        let all = || (0..n).flat_map(move |i| (i + 1..n).map(move |j| (i, j)));
        let mut force = Vec::new();
        let (f2, lap) = configurational_sums(&p, all(), &pot, &b, &mut force);
        let direct: f64 = force.iter().map(|f| f.norm_squared()).sum();
        assert!((f2 - direct).abs() <= 1e-12 * direct);
        let mut fd = 0.0;
        let h = 1e-6;
        let mut q = p.clone();
        let mut scratch = Vec::new();
        for i in 0..n {
            for axis in 0..2 {
                let x0 = q.pos[i][axis];
                q.pos[i][axis] = x0 + h;
                configurational_sums(&q, all(), &pot, &b, &mut scratch);
                let plus = scratch[i][axis];
                q.pos[i][axis] = x0 - h;
                configurational_sums(&q, all(), &pot, &b, &mut scratch);
                let minus = scratch[i][axis];
                q.pos[i][axis] = x0;
                fd -= (plus - minus) / (2.0 * h);
            }
        }
        eprintln!("{label}: Laplacian sum {lap:.8e}, finite differences {fd:.8e}");
        assert!(lap > 0.0);
        assert!(
            (lap - fd).abs() < 1e-5 * lap.abs(),
            "{label}: {lap} vs {fd}"
        );
    }
    check(HarmonicAttractive::new(0.05).unwrap(), "harmonic u = 0.05");
    check(Hertzian::new(1.0).unwrap(), "Hertzian");
}

/// In a thermalised soft-disk fluid (harmonic, phi = 0.7, T = 0.01,
/// Langevin) the configurational temperature equals the kinetic one.
#[test]
fn configurational_temperature_equals_kinetic_in_equilibrium() {
    let t = 0.01;
    let (p, l) = packing(256, 0.7, 10);
    let st = state(p, Periodic::new(l, l).unwrap());
    let thermostat = Langevin {
        temperature: t,
        friction: 0.5,
        seed: 3,
    };
    let mut e = engine(HarmonicAttractive::new(0.0).unwrap(), 0.05, st, thermostat);
    e.run(4000, false).unwrap();
    let (mut kin, mut conf) = (Vec::new(), Vec::new());
    for _ in 0..200 {
        e.run(50, false).unwrap();
        let temps = e.temperatures();
        kin.push(temps.kinetic);
        conf.push(temps.configurational);
    }
    let (mk, ek) = mean_err(&kin);
    let (mc, ec) = mean_err(&conf);
    eprintln!(
        "soft-disk fluid: T_kin / T = {:.4} +- {:.4}, T_conf / T = {:.4} +- {:.4}",
        mk / t,
        ek / t,
        mc / t,
        ec / t
    );
    assert!((mk - t).abs() < 4.0 * ek + 0.01 * t, "T_kin {mk} +- {ek}");
    assert!((mc - t).abs() < 4.0 * ec + 0.02 * t, "T_conf {mc} +- {ec}");
}

#[test]
fn bad_thermostat_settings_are_refused_with_the_field_and_value() {
    let st = || state(gas(50, 12.0, 0.0, 1), Periodic::new(12.0, 12.0).unwrap());
    let build = |t: Arc<dyn Thermostat>| {
        Integrator::new(
            Ghost { reach: 1.2 },
            NoDamping,
            Scheme::VelocityVerlet,
            0.05,
            0.4,
            st(),
        )
        .unwrap()
        .with_thermostat(Some(t))
        .map(|_| ())
        .unwrap_err()
        .to_string()
    };
    let cases: [(Arc<dyn Thermostat>, &str); 5] = [
        (
            Arc::new(Langevin {
                temperature: -1.0,
                friction: 1.0,
                seed: 0,
            }),
            "thermostat.temperature = -1",
        ),
        (
            Arc::new(Langevin {
                temperature: f64::NAN,
                friction: 1.0,
                seed: 0,
            }),
            "thermostat.temperature = NaN",
        ),
        (
            Arc::new(Dpd {
                temperature: 1.0,
                friction: 0.0,
                cutoff: None,
                seed: 0,
            }),
            "thermostat.friction = 0",
        ),
        (
            Arc::new(Langevin {
                temperature: 1.0,
                friction: -2.0,
                seed: 0,
            }),
            "thermostat.friction = -2",
        ),
        (
            Arc::new(Dpd {
                temperature: 1.0,
                friction: 1.0,
                cutoff: Some(1.3),
                seed: 0,
            }),
            "thermostat.Dpd.cutoff = 1.3",
        ),
    ];
    for (t, want) in cases {
        let message = build(t);
        assert!(message.contains(want), "{message:?} lacks {want:?}");
        assert!(message.contains("allowed"), "{message}");
    }
}
