//! Frames per second of `render` (and of `render` plus PNG encoding) for
//! random bidisperse frames of N = 1000 and N = 20000 disks at phi = 0.84,
//! 800 px wide, contacts drawn, in the species and speed modes.
//!
//! `cargo run --release -p rheodisk-render --example render_speed [DIR]`;
//! with `DIR`, the pictures are also written there as PNG and SVG.

use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rheodisk_render::{ColorMode, Frame, RenderOptions, render, write_png, write_svg};
use std::time::Instant;

/// `n` disks (half of diameter 1, half 1.4) at random in a square box at
/// packing fraction 0.84, sheared by strain 0.3, with random velocities.
fn random_frame(n: usize, seed: u64) -> Frame {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let area = n as f64 / 2.0 * std::f64::consts::PI / 4.0 * (1.0 + 1.96);
    let l = (area / 0.84).sqrt();
    let strain = 0.3;
    let shear_rate = 1e-3;
    let pos: Vec<[f64; 2]> = (0..n)
        .map(|_| [rng.random::<f64>() * l, rng.random::<f64>() * l])
        .collect();
    let vel = pos
        .iter()
        .map(|p| {
            [
                shear_rate * (p[1] - 0.5 * l) + 1e-3 * (rng.random::<f64>() - 0.5),
                1e-3 * (rng.random::<f64>() - 0.5),
            ]
        })
        .collect();
    Frame {
        step: 1000,
        box_lengths: (l, l),
        tilt: (strain * l + 0.5 * l).rem_euclid(l) - 0.5 * l,
        pos,
        vel: Some(vel),
        diameter: (0..n).map(|k| if k % 2 == 0 { 1.0 } else { 1.4 }).collect(),
        mass: vec![1.0; n],
        type_id: (0..n as u32).map(|k| k % 2).collect(),
        type_names: vec!["small".into(), "large".into()],
        id: (0..n as u32).collect(),
        contacts: None,
        log: vec![
            ("strain".into(), strain),
            ("phi".into(), 0.84),
            ("u".into(), 0.01),
            ("shear_rate".into(), shear_rate),
        ],
        vectors: Vec::new(),
    }
}

fn main() {
    let dir = std::env::args().nth(1);
    for n in [1000, 20000] {
        let frame = random_frame(n, 7);
        for mode in [ColorMode::Species, ColorMode::Speed, ColorMode::Nonaffine] {
            let options = RenderOptions {
                color_mode: mode,
                ..RenderOptions::default()
            };
            let reps = if n > 5000 { 10 } else { 40 };
            let t = Instant::now();
            let mut size = (0, 0);
            for _ in 0..reps {
                let img = render(&frame, &options).expect("renders");
                size = (img.width(), img.height());
            }
            let render_fps = reps as f64 / t.elapsed().as_secs_f64();
            let t = Instant::now();
            for _ in 0..reps {
                let img = render(&frame, &options).expect("renders");
                let mut png = Vec::new();
                img.encode_png(&mut png).expect("encodes");
            }
            let png_fps = reps as f64 / t.elapsed().as_secs_f64();
            println!(
                "N = {n:5}  {mode:9}  {}x{} px: render {render_fps:7.1} frames/s, render + PNG {png_fps:7.1} frames/s",
                size.0, size.1
            );
            if let Some(dir) = &dir {
                let stem = format!("{dir}/render_{n}_{mode}");
                write_png(&frame, &options, format!("{stem}.png")).expect("writes PNG");
                write_svg(&frame, &options, format!("{stem}.svg")).expect("writes SVG");
            }
        }
    }
}
