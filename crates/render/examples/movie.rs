//! A GIF (and, with ffmpeg on PATH, an MP4) of a random bidisperse packing
//! sheared affinely from strain 0 to 1, frames made lazily by a closure.
//!
//! `cargo run --release -p rheodisk-render --example movie [DIR] [N] [FRAMES]`
//! (defaults: the system's temporary folder, 1000 disks, 40 frames).

use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rheodisk_render::{
    ColorMode, Frame, MovieOptions, RenderOptions, ffmpeg_available, from_fn, write_gif, write_mp4,
};
use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let dir = args
        .next()
        .map(std::path::PathBuf::from)
        .unwrap_or_else(std::env::temp_dir);
    let n: usize = args.next().map_or(1000, |s| s.parse().expect("N"));
    let count: usize = args.next().map_or(40, |s| s.parse().expect("FRAMES"));

    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let area = n as f64 / 2.0 * std::f64::consts::PI / 4.0 * (1.0 + 1.96);
    let l = (area / 0.8).sqrt();
    let start: Vec<[f64; 2]> = (0..n)
        .map(|_| [rng.random::<f64>() * l, rng.random::<f64>() * l])
        .collect();
    let rate = 1.0 / count as f64;
    // Frame k: strain k/count, every disk carried by the affine flow.
    let frame = move |k: usize| -> Result<Frame, std::convert::Infallible> {
        let strain = k as f64 * rate;
        let pos = start
            .iter()
            .map(|p| [p[0] + strain * (p[1] - 0.5 * l), p[1]])
            .collect();
        Ok(Frame {
            step: k as u64,
            box_lengths: (l, l),
            tilt: (strain * l + 0.5 * l).rem_euclid(l) - 0.5 * l,
            pos,
            diameter: (0..n).map(|i| if i % 2 == 0 { 1.0 } else { 1.4 }).collect(),
            mass: vec![1.0; n],
            type_id: (0..n as u32).map(|i| i % 2).collect(),
            type_names: vec!["small".into(), "large".into()],
            id: (0..n as u32).collect(),
            log: vec![("strain".into(), strain), ("u".into(), 0.01)],
            ..Frame::default()
        })
    };
    let options = MovieOptions {
        render: RenderOptions {
            width: 600,
            color_mode: ColorMode::Contacts,
            ..RenderOptions::default()
        },
        ..MovieOptions::default()
    };
    let gif = dir.join("rheodisk-movie.gif");
    let t = Instant::now();
    let info = write_gif(from_fn(count, &frame), &options, &gif, |_, _| {}).expect("GIF");
    println!(
        "{}: {} frames {}x{} in {:.2} s",
        gif.display(),
        info.frames,
        info.width,
        info.height,
        t.elapsed().as_secs_f64()
    );
    if ffmpeg_available() {
        let mp4 = dir.join("rheodisk-movie.mp4");
        let t = Instant::now();
        let info = write_mp4(from_fn(count, &frame), &options, &mp4, |_, _| {}).expect("MP4");
        println!(
            "{}: {} frames in {:.2} s",
            mp4.display(),
            info.frames,
            t.elapsed().as_secs_f64()
        );
    } else {
        println!("ffmpeg is not on PATH: no MP4");
    }
}
