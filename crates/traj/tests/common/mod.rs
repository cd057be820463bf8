//! Deterministic sample frames for the format tests.

#![allow(dead_code)]

use rheodisk_traj::Frame;

/// SplitMix64: a tiny seeded generator, enough for test data.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A bidisperse frame of `n` disks in a sheared box. With `inside`, every
/// position is inside the tilted cell; otherwise some `x` lie outside it
/// (still `0 <= y < L_y`), as the engine may leave them.
pub fn sample_frame(n: usize, seed: u64, inside: bool) -> Frame {
    let mut rng = Rng::new(seed);
    let (lx, ly) = (18.601439558821635, 17.3 + rng.uniform());
    let gamma = 0.1 + 0.01 * (seed % 7) as f64;
    let tilt = gamma * ly - (gamma * ly / lx).round() * lx;
    let mut pos = Vec::with_capacity(n);
    for _ in 0..n {
        let (s, t) = (rng.uniform(), rng.uniform());
        let mut x = s * lx + t * tilt;
        if !inside {
            x += (rng.uniform() * 4.0 - 2.0).round() * lx + rng.uniform() * 1e-3;
        }
        pos.push([x, t * ly]);
    }
    let type_id: Vec<u32> = (0..n).map(|k| (k % 2) as u32).collect();
    let diameter = type_id
        .iter()
        .map(|&t| if t == 0 { 1.0 } else { 1.4 })
        .collect();
    let mass = (0..n)
        .map(|k| {
            if k % 3 == 0 {
                1.0
            } else {
                1.0 + 0.1 * rng.uniform()
            }
        })
        .collect();
    let vel = (0..n)
        .map(|_| [0.1 * rng.uniform() - 0.05, 0.1 * rng.uniform() - 0.05])
        .collect();
    let contacts = (0..n).map(|_| (rng.next_u64() % 7) as u32).collect();
    let id = (0..n as u32).rev().collect();
    Frame {
        step: 1000 * seed,
        box_lengths: (lx, ly),
        tilt,
        pos,
        vel: Some(vel),
        diameter,
        mass,
        type_id,
        type_names: vec!["small".into(), "large".into()],
        id,
        contacts: Some(contacts),
        log: vec![
            ("strain".into(), gamma),
            ("time".into(), 0.1 * seed as f64 + 1e-17),
            ("sigma_xy".into(), -rng.uniform() * 1e-5),
        ],
        vectors: Vec::new(),
    }
}
