use super::*;
use crate::Sample;
use rheodisk_boundary::{
    Boundary, Drive, DriveState, LeesEdwards, Vec2, WallDrive, WallState, Walls,
};
use rheodisk_integrate::forces::{pair_forces, visit_pairs};
use rheodisk_integrate::{
    BOTTOM_WALL, FullRangeDamping, MOBILE, PairForce, PairSums, PairVisitor, Particles, TOP_WALL,
};
use rheodisk_neighbour::NeighbourList;
use rheodisk_potential::{HarmonicAttractive, PairPotential};

/// SplitMix64: a small deterministic generator for test inputs.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Standard normal (Box-Muller).
    fn normal(&mut self) -> f64 {
        let u = 1.0 - self.uniform();
        let v = self.uniform();
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

fn snapshot<'a>(
    p: &'a Particles,
    sums: &'a PairSums,
    pairs: &'a dyn PairVisitor,
    box_lengths: (f64, f64),
    shear_rate: f64,
    walls: Option<WallState>,
) -> Snapshot<'a> {
    let flow_range = walls.map_or((0.0, box_lengths.1), |w| (w.bottom(), w.top()));
    Snapshot {
        step: 1,
        time: 1.0,
        strain: 0.1,
        shear_rate,
        box_lengths,
        flow_range,
        walls,
        particles: p,
        force: &[],
        sums,
        pairs,
        ledger: None,
    }
}

/// Disks on rows at `y0 + k + 1/4` and `y0 + k + 3/4` (`k < rows_of_slabs`),
/// `per_row` to a row, spread evenly over `lx`: with unit slabs over
/// `[y0, y0 + rows_of_slabs)`, each slab holds two rows whose mean `y` is
/// the slab centre.
fn two_rows_per_slab(lx: f64, y0: f64, slabs: usize, per_row: usize) -> Vec<Vec2> {
    let mut pos = Vec::new();
    for k in 0..slabs {
        for (row, dy) in [0.25, 0.75].into_iter().enumerate() {
            for i in 0..per_row {
                let x = (i as f64 + 0.5 * row as f64 + 0.25) * lx / per_row as f64;
                pos.push(Vec2::new(x, y0 + k as f64 + dy));
            }
        }
    }
    pos
}

/// The interacting pairs of a neighbour list with the plain arithmetic.
struct ListPairs<'a, B: Boundary> {
    particles: &'a Particles,
    list: &'a NeighbourList,
    potential: HarmonicAttractive,
    damping: FullRangeDamping,
    boundary: B,
}

impl<B: Boundary> PairVisitor for ListPairs<'_, B> {
    fn for_each_pair(&self, f: &mut dyn FnMut(&PairForce)) {
        visit_pairs(
            self.particles,
            self.list.pairs(),
            &self.potential,
            &self.damping,
            &self.boundary,
            f,
        );
    }
}

fn close(profile: &mut Profile) -> ProfileFrame {
    profile.close_frame(0.0, 0.0, true).expect("observations")
}

#[test]
fn affine_lees_edwards_flow_gives_the_imposed_rate_in_every_slab() {
    // Triangular lattice: 10 disks to a row, 12 rows `sqrt(3)/2` apart,
    // two rows to each of 6 slabs, centred in their slab.
    let (nx, rows) = (10, 12);
    let dy = 0.75_f64.sqrt();
    let (lx, ly) = (nx as f64, rows as f64 * dy);
    let mut pos = Vec::new();
    for j in 0..rows {
        for i in 0..nx {
            let x = i as f64 + 0.5 * (j % 2) as f64;
            pos.push(Vec2::new(x, (j as f64 + 0.5) * dy));
        }
    }
    let mut p = Particles::at_rest(pos, vec![1.0; nx * rows]);
    let g = 0.02;
    let sums = PairSums::default();
    let mut prof = Profile::new(6);
    prof.observe(&snapshot(&p, &sums, &(), (lx, ly), g, None));
    prof.observe(&snapshot(&p, &sums, &(), (lx, ly), g, None));
    let f = close(&mut prof);
    assert_eq!(f.reference_rate, g);
    assert!(f.periodic);
    let h = ly / 6.0;
    for s in &f.slabs {
        assert!((s.shear_rate - g).abs() < 1e-12, "{s:?}");
        assert!((s.velocity_x - g * s.y).abs() < 1e-12, "{s:?}");
        assert_eq!(s.disks, 20.0);
        let phi = 20.0 * std::f64::consts::FRAC_PI_4 / (lx * h);
        assert!((s.area_fraction - phi).abs() < 1e-12);
        // Bulk triangular lattice at contact: six touching neighbours; the
        // pair list is empty here, so no neighbour is counted.
        assert_eq!(s.z, 0.0);
    }
    let b = f.band();
    assert_eq!(b.slow_fraction, 0.0);
    assert_eq!(b.slow_run, None);
    assert!((b.rate_ratio - 1.0).abs() < 1e-9, "{}", b.rate_ratio);

    // Any peculiar velocities: the mean of the slab rates is still the
    // imposed rate (the periodic central differences telescope).
    let mut rng = Rng(7);
    for c in &mut p.vel {
        *c = Vec2::new(0.05 * rng.normal(), 0.05 * rng.normal());
    }
    prof.observe(&snapshot(&p, &sums, &(), (lx, ly), g, None));
    let f = close(&mut prof);
    let mean = f.slabs.iter().map(|s| s.shear_rate).sum::<f64>() / 6.0;
    assert!((mean - g).abs() < 1e-12 * g.abs().max(1.0), "{mean}");
    assert!(f.slabs.iter().any(|s| (s.shear_rate - g).abs() > 1e-3));
}

#[test]
fn empty_slabs_are_interpolated_across_the_lees_edwards_jump() {
    // Disks only in slab 1 and 2 of 4 (y in [0, 8)), all with lab v_x set
    // by hand: slab 1 at 1.0, slab 2 at 2.0; gammadot = 0.25, so the jump
    // over L_y = 8 is 2.
    let pos = vec![Vec2::new(1.0, 3.0), Vec2::new(1.0, 5.0)];
    let mut p = Particles::at_rest(pos, vec![1.0; 2]);
    let g = 0.25;
    p.vel[0].x = 1.0 - g * 3.0;
    p.vel[1].x = 2.0 - g * 5.0;
    let sums = PairSums::default();
    let mut prof = Profile::new(4);
    prof.observe(&snapshot(&p, &sums, &(), (4.0, 8.0), g, None));
    let f = close(&mut prof);
    let v: Vec<f64> = f.slabs.iter().map(|s| s.velocity_x).collect();
    // Slab 3 lies one slab above slab 2 (2.0) and two below slab 1 + 4
    // (1.0 + 2): 7/3; slab 0 two above slab 2 - 4 (0.0) and one below slab 1
    // (1.0): 2/3.
    assert!((v[0] - 2.0 / 3.0).abs() < 1e-12, "{v:?}");
    assert!((v[3] - 7.0 / 3.0).abs() < 1e-12, "{v:?}");
    let mean = f.slabs.iter().map(|s| s.shear_rate).sum::<f64>() / 4.0;
    assert!((mean - g).abs() < 1e-12);
    assert_eq!(f.slabs[0].z, 0.0);
    let rows = f.csv_rows();
    assert_eq!(rows.lines().count(), 4);
    assert!(!rows.contains("NaN") && !rows.contains("inf"), "{rows}");
    assert_eq!(
        ProfileFrame::CSV_HEADER.split(',').count(),
        rows.lines().next().unwrap().split(',').count()
    );
}

#[test]
fn csv_headers_are_exact_and_missing_errors_read_nan() {
    let p = Particles::at_rest(vec![Vec2::new(1.0, 1.0)], vec![1.0]);
    let sums = PairSums::default();
    let mut prof = Profile::new(2);
    assert_eq!(
        prof.window_csv(2),
        "slab,y,disks,disks_err,area_fraction,area_fraction_err,velocity_x,velocity_x_err,\
         shear_rate,shear_rate_err,z,z_err,z_contact,z_contact_err,sigma,sigma_err\n"
    );
    assert_eq!(
        ProfileFrame::CSV_HEADER,
        "strain,time,slab,y,disks,area_fraction,velocity_x,shear_rate,z,z_contact,sigma,reference_rate"
    );
    assert_eq!(prof.close_frame(0.0, 0.0, true), None);
    for k in 0..4 {
        prof.observe(&snapshot(&p, &sums, &(), (4.0, 4.0), 0.1, None));
        prof.close_frame(k as f64, k as f64, true);
    }
    assert_eq!(prof.window_frames(), 4);
    let csv = prof.window_csv(2);
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 3);
    assert!(lines[1].starts_with("0,1e0,1e0,0e0,"), "{}", lines[1]);
    assert!(!csv.contains("NaN"));
    // Three blocks need six frames: the errors are not estimated.
    assert!(prof.window_csv(3).lines().nth(1).unwrap().contains("NaN"));
    assert_eq!(prof.window(3)[0].disks.blocks, 0);
}

/// A random, overlapping packing of `n` disks (diameters 1 and 1.4) in
/// `[0, lx) x [y0, y1)` with random velocities.
fn random_disks(rng: &mut Rng, n: usize, lx: f64, (y0, y1): (f64, f64)) -> Particles {
    let pos = (0..n)
        .map(|_| Vec2::new(lx * rng.uniform(), y0 + (y1 - y0) * rng.uniform()))
        .collect();
    let diam = (0..n).map(|i| if i % 2 == 0 { 1.0 } else { 1.4 }).collect();
    let mut p = Particles::at_rest(pos, diam);
    for (i, c) in p.vel.iter_mut().enumerate() {
        *c = Vec2::new(0.05 * rng.normal(), 0.05 * rng.normal());
        p.mass[i] = 1.0 + 0.5 * (i % 3) as f64;
    }
    p
}

/// Mean of the slab `sigma`s of one observation of `snap`, for `slabs` slabs.
fn mean_slab_sigma(snap: &Snapshot<'_>, slabs: usize) -> (f64, ProfileFrame) {
    let mut prof = Profile::new(slabs);
    prof.observe(snap);
    let f = close(&mut prof);
    let mean = f.slabs.iter().map(|s| s.sigma).sum::<f64>() / slabs as f64;
    (mean, f)
}

#[test]
fn slab_stresses_average_to_the_global_stress_under_lees_edwards() {
    let mut rng = Rng(11);
    let (lx, ly, g) = (9.0, 9.0, 0.01);
    let p = random_disks(&mut rng, 60, lx, (0.0, ly));
    let potential = HarmonicAttractive::new(0.05).unwrap();
    let damping = FullRangeDamping { b: 0.7 };
    let boundary = LeesEdwards::at_strain(lx, ly, g, 0.37).unwrap();
    let mut list = NeighbourList::new(potential.range(1.4), 0.3).unwrap();
    list.build(&p.pos, &p.diameter, &boundary, |d| potential.range(d))
        .unwrap();
    let mut force = vec![Vec2::zeros(); p.len()];
    let sums = pair_forces(&p, &list, &potential, &damping, &boundary, &mut force);
    assert!(sums.interacting > 50 && sums.overlapping > 20, "{sums:?}");
    let pairs = ListPairs {
        particles: &p,
        list: &list,
        potential,
        damping,
        boundary,
    };
    let snap = snapshot(&p, &sums, &pairs, (lx, ly), g, None);
    let sample = Sample::from_snapshot(&snap);
    // The kinetic (3 %) and dissipative (40 %) parts are not negligible.
    assert!(sample.sigma_kinetic.abs() > 1e-2 * sample.sigma.abs());
    assert!(sample.sigma_dissipative.abs() > 1e-1 * sample.sigma.abs());
    for slabs in [1, 3, 5, 8] {
        let (mean, f) = mean_slab_sigma(&snap, slabs);
        assert!(
            (mean - sample.sigma).abs() <= 1e-12 * sample.sigma.abs(),
            "{slabs}: {mean} vs {}",
            sample.sigma
        );
        // Neighbours and contacts per disk, weighted by disks, are the
        // global ones (no walls: two ends per pair on both sides).
        let n = p.len() as f64;
        let z: f64 = f.slabs.iter().map(|s| s.z * s.disks).sum::<f64>() / n;
        let zc: f64 = f.slabs.iter().map(|s| s.z_contact * s.disks).sum::<f64>() / n;
        assert!((z - sample.z).abs() < 1e-12, "{z} vs {}", sample.z);
        assert!((zc - sample.z_contact).abs() < 1e-12);
        let phi = f.slabs.iter().map(|s| s.area_fraction).sum::<f64>() / slabs as f64;
        assert!((phi - p.disk_area() / (lx * ly)).abs() < 1e-12);
    }
}

#[test]
fn slab_stresses_average_to_the_global_stress_between_walls() {
    let mut rng = Rng(23);
    let (lx, ly) = (9.0, 14.0);
    let mut walls_box = Walls::new(lx, ly, 2.0, 10.0).unwrap();
    let walls = DriveState::new(Drive::Wall(WallDrive::Rate(0.01)), &mut walls_box)
        .unwrap()
        .walls(&walls_box)
        .unwrap();
    let mut p = random_disks(&mut rng, 45, lx, (2.0, 10.0));
    p.wall = vec![MOBILE; p.len()];
    // Four disks per wall, 2.25 apart: wall disks never interact with each
    // other (range 1.1 d).
    for (tag, y) in [(BOTTOM_WALL, 1.5), (TOP_WALL, 10.5)] {
        for k in 0..4 {
            p.pos.push(Vec2::new(0.5 + 2.25 * k as f64, y));
            p.diameter.push(1.0);
            p.mass.push(1.0);
            p.id.push(p.id.len() as u32);
            p.correction.push(Vec2::zeros());
            p.vel.push(walls.velocity(usize::from(tag == TOP_WALL)));
            p.wall.push(tag);
        }
    }
    let potential = HarmonicAttractive::new(0.05).unwrap();
    let damping = FullRangeDamping { b: 0.7 };
    let mut list = NeighbourList::new(potential.range(1.4), 0.3).unwrap();
    list.build(&p.pos, &p.diameter, &walls_box, |d| potential.range(d))
        .unwrap();
    let mut force = vec![Vec2::zeros(); p.len()];
    let sums = pair_forces(&p, &list, &potential, &damping, &walls_box, &mut force);
    let pairs = ListPairs {
        particles: &p,
        list: &list,
        potential,
        damping,
        boundary: walls_box,
    };
    let (mut wall_wall, mut wall_mobile) = (0, 0);
    pairs.for_each_pair(&mut |f| match (p.is_mobile(f.i), p.is_mobile(f.j)) {
        (false, false) => wall_wall += 1,
        (true, true) => {}
        _ => wall_mobile += 1,
    });
    assert_eq!(wall_wall, 0);
    assert!(wall_mobile > 0, "the test must exercise wall-mobile pairs");
    let snap = snapshot(&p, &sums, &pairs, (lx, ly), 0.0, Some(walls));
    assert_eq!(snap.flow_range, (2.0, 10.0));
    let sample = Sample::from_snapshot(&snap);
    assert!(sample.sigma_kinetic.abs() > 1e-2 * sample.sigma.abs());
    for slabs in [1, 4, 6] {
        let (mean, f) = mean_slab_sigma(&snap, slabs);
        assert!(
            (mean - sample.sigma).abs() <= 1e-12 * sample.sigma.abs(),
            "{slabs}: {mean} vs {}",
            sample.sigma
        );
        assert!(!f.periodic);
        assert_eq!(f.reference_rate, walls.wall_rate());
        let disks: f64 = f.slabs.iter().map(|s| s.disks).sum();
        assert_eq!(disks, 45.0);
    }
}

/// Lab `v_x` at `y` of a Lees-Edwards flow at mean rate `g` over `[0, l)`
/// with a band at rest over `[a, a + w)` (taken periodically): the rate is
/// `g l / (l - w)` outside the band, 0 inside, and `v(0) = 0`.
fn banded_velocity(y: f64, g: f64, l: f64, a: f64, w: f64) -> f64 {
    let overlap = |lo: f64, hi: f64| (y.min(hi) - lo.max(0.0)).max(0.0);
    let (a, b) = (a.rem_euclid(l), a.rem_euclid(l) + w);
    let in_band = overlap(a, b.min(l)) + if b > l { overlap(0.0, b - l) } else { 0.0 };
    g * l / (l - w) * (y - in_band)
}

/// A Lees-Edwards box of 20 unit slabs, 10 disks a row, with the banded
/// flow of [`banded_velocity`] (band `[a, a + 5)`) as peculiar velocities.
fn banded_lees_edwards(a: f64, g: f64) -> Particles {
    let pos = two_rows_per_slab(10.0, 0.0, 20, 10);
    let n = pos.len();
    let mut p = Particles::at_rest(pos, vec![1.0; n]);
    for i in 0..n {
        let y = p.pos[i].y;
        p.vel[i].x = banded_velocity(y, g, 20.0, a, 5.0) - g * y;
    }
    p
}

#[test]
fn a_moving_band_is_followed_frame_by_frame_and_not_averaged_away() {
    let g = 0.01;
    let sums = PairSums::default();
    let mut prof = Profile::new(20);
    // The band [a, a + 5) with a = b + 1/2 sits across slab boundaries: its
    // edge slabs are half in it. Slabs b + 1 .. b + 4 are slow (rate
    // g l / (l - w) / 16 < 0.1 g), the half-filled edge slabs are not, so
    // the run is 4 slabs (the band is 5 high) with the band's centre.
    let starts = [1.0, 6.0, 11.0, 16.0];
    for round in 0..2 {
        for (k, &b) in starts.iter().enumerate() {
            let p = banded_lees_edwards(b + 0.5, g);
            for _ in 0..2 {
                prof.observe(&snapshot(&p, &sums, &(), (10.0, 20.0), g, None));
            }
            let t = (4 * round + k) as f64;
            let f = prof.close_frame(g * t, t, true).unwrap();
            let mean = f.slabs.iter().map(|s| s.shear_rate).sum::<f64>() / 20.0;
            assert!((mean - g).abs() < 1e-12);
            let band = f.band();
            let run = band.slow_run.expect("a band");
            let centre = (b + 3.0).rem_euclid(20.0);
            assert!((run.centre - centre).abs() < 1e-9, "{b}: {run:?}");
            assert!((run.width - 5.0).abs() <= 1.0 + 1e-12, "{run:?}");
            assert_eq!(run.slabs, 4);
            assert!((band.slow_fraction - 0.25).abs() <= 1.0 / 20.0 + 1e-12);
            assert_eq!(band.slow_fraction, 0.2);
            assert!(band.rate_ratio > 10.0, "{}", band.rate_ratio);
        }
    }
    let band = prof.band(2).unwrap();
    assert_eq!((band.frames, band.frames_with_band), (8, 8));
    assert!((band.slow_fraction.mean - 0.2).abs() < 1e-12);
    assert_eq!(band.slow_fraction.err, 0.0);
    assert_eq!(band.slow_fraction.blocks, 2);
    assert!((band.band_width.unwrap().mean - 4.0).abs() < 1e-12);
    // The band climbs 5 a frame: centres 4, 9, 14, 19, then 4 again, which
    // the unwrapping reads as 24, 29, 34, 39; mean 21.5, wrapped to 1.5.
    let centre = band.band_centre.unwrap();
    assert!((centre.mean - 1.5).abs() < 1e-9, "{centre:?}");
    // The same measure on the window-averaged profile: the band positions
    // tile the gap, so the averaged rates are nowhere slow.
    let averaged: Vec<f64> = prof.window(2).iter().map(|s| s.shear_rate.mean).collect();
    let on_average = FrameBand::from_rates(&averaged, g, (0.0, 20.0), true);
    assert_eq!(on_average.slow_fraction, 0.0);
    assert!(on_average.rate_ratio < 2.0, "{}", on_average.rate_ratio);
}

#[test]
fn a_band_at_rest_on_the_bottom_wall_is_measured_within_a_slab() {
    // Walls at y = 1 and 21, top wall at v_w = 20 g: the disks below y = 6
    // are at rest, those above shear at g' = v_w / 15.
    let g = 0.01;
    let mut walls_box = Walls::new(10.0, 25.0, 1.0, 21.0).unwrap();
    let walls = DriveState::new(Drive::Wall(WallDrive::Rate(g)), &mut walls_box)
        .unwrap()
        .walls(&walls_box)
        .unwrap();
    let pos = two_rows_per_slab(10.0, 1.0, 20, 10);
    let n = pos.len();
    let mut p = Particles::at_rest(pos, vec![1.0; n]);
    let g_band = walls.top_velocity() / 15.0;
    for i in 0..n {
        p.vel[i].x = g_band * (p.pos[i].y - 6.0).max(0.0);
    }
    let sums = PairSums::default();
    let mut prof = Profile::new(20);
    prof.observe(&snapshot(&p, &sums, &(), (10.0, 25.0), 0.0, Some(walls)));
    let f = close(&mut prof);
    assert!((f.reference_rate - g).abs() < 1e-15);
    for s in &f.slabs[6..] {
        assert!((s.shear_rate - g_band).abs() < 1e-12, "{s:?}");
    }
    let band = f.band();
    let run = band.slow_run.unwrap();
    // The band [1, 6): height 5, centre 3.5; the slab just below y = 6 sees
    // the flow above through its central difference and is not slow.
    assert_eq!(run.slabs, 4);
    assert!((run.width - 5.0).abs() <= 1.0 + 1e-12);
    assert!((run.centre - 3.5).abs() <= 1.0, "{run:?}");
    assert!((band.slow_fraction - 0.25).abs() <= 1.0 / 20.0 + 1e-12);
    assert!(band.rate_ratio > 10.0);
}

#[test]
fn noisy_homogeneous_flow_has_a_small_slow_fraction() {
    // 40 disks per unit slab, thermal spread s_v = 8 g of v_x, 5
    // observations per frame: the local rate scatters by about
    // delta = s_v / (h sqrt(2 n M)) = 8 g / 20 = 0.4 g, and the Gaussian
    // probability of |gammadot_loc| < 0.1 g is
    // Phi(-2.25) - Phi(-2.75) = 0.0092. Measured over 50 frames of 20 slabs
    // (seed 2024): slow fraction 0.012 +- 0.003 (12 slow slab-frames of
    // 1000, single slabs, in 10 frames), rate ratio 2.13 +- 0.04.
    let (g, s_v) = (0.01, 0.08);
    let pos = two_rows_per_slab(20.0, 0.0, 20, 20);
    let n = pos.len();
    let mut p = Particles::at_rest(pos, vec![1.0; n]);
    let sums = PairSums::default();
    let mut rng = Rng(2024);
    let mut prof = Profile::new(20);
    for _ in 0..50 {
        for _ in 0..5 {
            for c in &mut p.vel {
                *c = Vec2::new(s_v * rng.normal(), s_v * rng.normal());
            }
            prof.observe(&snapshot(&p, &sums, &(), (20.0, 20.0), g, None));
        }
        prof.close_frame(0.0, 0.0, true);
    }
    let band = prof.band(5).unwrap();
    let slow = band.slow_fraction.mean;
    assert!(slow > 0.002 && slow < 0.025, "{band:?}");
    assert!(
        band.rate_ratio.mean > 1.0 && band.rate_ratio.mean < 3.0,
        "{band:?}"
    );
    // The scatter of the local rate is near the estimate 0.4 g.
    let rates: Vec<f64> = prof
        .frames()
        .iter()
        .flat_map(|f| f.slabs.iter().map(|s| s.shear_rate))
        .collect();
    let var = rates.iter().map(|r| (r - g).powi(2)).sum::<f64>() / rates.len() as f64;
    assert!((var.sqrt() / g - 0.4).abs() < 0.05, "{}", var.sqrt() / g);
}

#[test]
fn a_profile_restored_from_serde_continues_bit_for_bit() {
    let g = 0.01;
    let sums = PairSums::default();
    let mut rng = Rng(5);
    let mut noisy = |a: f64| {
        let mut p = banded_lees_edwards(a, g);
        for c in &mut p.vel {
            c.x += 0.003 * rng.normal();
            c.y = 0.003 * rng.normal();
        }
        p
    };
    let mut prof = Profile::new(20);
    for (k, a) in [1.3, 4.7, 9.1].into_iter().enumerate() {
        let p = noisy(a);
        prof.observe(&snapshot(&p, &sums, &(), (10.0, 20.0), g, None));
        prof.close_frame(k as f64, k as f64, k > 0);
    }
    // An open frame with one observation.
    let p = noisy(12.9);
    prof.observe(&snapshot(&p, &sums, &(), (10.0, 20.0), g, None));
    let text = serde_json::to_string(&prof).unwrap();
    let mut restored: Profile = serde_json::from_str(&text).unwrap();
    let more = [noisy(15.2), noisy(17.8)];
    for q in [&mut prof, &mut restored] {
        q.observe(&snapshot(&more[0], &sums, &(), (10.0, 20.0), g, None));
    }
    let (a, b) = (
        prof.close_frame(3.0, 3.0, true),
        restored.close_frame(3.0, 3.0, true),
    );
    assert_eq!(a, b);
    assert!(a.is_some());
    for q in [&mut prof, &mut restored] {
        q.observe(&snapshot(&more[1], &sums, &(), (10.0, 20.0), g, None));
        q.close_frame(4.0, 4.0, true);
    }
    assert_eq!(prof.window_frames(), 4);
    assert_eq!(prof.window_csv(2), restored.window_csv(2));
    assert_eq!(prof.band(2), restored.band(2));
    assert_eq!(prof.window(2), restored.window(2));
    assert_eq!(
        serde_json::to_string(&prof).unwrap(),
        serde_json::to_string(&restored).unwrap()
    );
}
