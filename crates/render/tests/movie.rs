//! Movies: a GIF of a few frames decodes back to as many frames of the
//! picture's size; source errors and size changes are reported.

use rheodisk_render::{
    Frame, FrameSource, MovieOptions, RenderError, RenderOptions, ffmpeg_available, from_fn,
    render, write_gif, write_gif_to, write_mp4,
};
use std::cell::Cell;

fn frame(strain: f64) -> Frame {
    let l = 6.0;
    let pos: Vec<[f64; 2]> = (0..9)
        .map(|k| {
            [
                (k % 3) as f64 * 2.0 + 1.0 + strain * (k / 3) as f64,
                (k / 3) as f64 * 2.0 + 1.0,
            ]
        })
        .collect();
    Frame {
        box_lengths: (l, l),
        tilt: (strain * l + 0.5 * l).rem_euclid(l) - 0.5 * l,
        diameter: (0..9).map(|k| if k % 2 == 0 { 1.0 } else { 1.4 }).collect(),
        type_id: (0..9).map(|k| k % 2).collect(),
        type_names: vec!["small".into(), "large".into()],
        id: (0..9).collect(),
        mass: vec![1.0; 9],
        pos,
        log: vec![("strain".into(), strain)],
        ..Frame::default()
    }
}

fn options() -> MovieOptions {
    MovieOptions {
        render: RenderOptions {
            width: 120,
            ..RenderOptions::default()
        },
        fps: 5.0,
        gif_speed: 20,
        batch: 2,
    }
}

#[test]
fn gif_of_three_frames_decodes_to_three_frames_of_the_right_size() {
    let frames: Vec<Frame> = (0..3).map(|k| frame(0.1 * k as f64)).collect();
    let first = render(&frames[0], &options().render).unwrap();
    let mut bytes = Vec::new();
    let calls = Cell::new(0);
    let info = write_gif_to(&frames[..], &options(), &mut bytes, |done, total| {
        calls.set(calls.get() + 1);
        assert_eq!(total, 3);
        assert_eq!(done, calls.get());
    })
    .unwrap();
    assert_eq!(calls.get(), 3);
    assert_eq!(
        (info.frames, info.width, info.height),
        (3, first.width(), first.height())
    );

    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = opts.read_info(bytes.as_slice()).unwrap();
    assert_eq!(
        (dec.width() as u32, dec.height() as u32),
        (first.width(), first.height())
    );
    let mut n = 0;
    while let Some(f) = dec.read_next_frame().unwrap() {
        assert_eq!(
            (f.width as u32, f.height as u32),
            (first.width(), first.height())
        );
        assert_eq!(f.delay, 20);
        // The top-left corner is background (white) after quantisation.
        let px = &f.buffer[..3];
        assert!(px.iter().all(|&c| c > 240), "{px:?}");
        n += 1;
    }
    assert_eq!(n, 3);
}

#[test]
fn gif_file_from_a_lazy_source() {
    let path = std::env::temp_dir().join(format!("rheodisk-render-{}.gif", std::process::id()));
    let source = from_fn(4, |i| Ok::<_, std::io::Error>(frame(0.05 * i as f64)));
    assert_eq!(source.len(), 4);
    let info = write_gif(source, &options(), &path, |_, _| {}).unwrap();
    assert_eq!(info.frames, 4);
    let bytes = std::fs::read(&path).unwrap();
    std::fs::remove_file(&path).unwrap();
    assert_eq!(&bytes[..6], b"GIF89a");
}

#[test]
fn a_failing_source_names_the_frame() {
    let source = from_fn(5, |i| {
        if i == 3 {
            Err(std::io::Error::other("truncated trajectory"))
        } else {
            Ok(frame(0.0))
        }
    });
    let err = write_gif_to(source, &options(), Vec::new(), |_, _| {}).unwrap_err();
    assert!(matches!(err, RenderError::Source { index: 3, .. }), "{err}");
    assert!(err.to_string().contains("truncated trajectory"));
}

#[test]
fn empty_movies_and_changing_boxes_fail() {
    let none: Vec<Frame> = Vec::new();
    let err = write_gif_to(none, &options(), Vec::new(), |_, _| {}).unwrap_err();
    assert!(matches!(err, RenderError::EmptyMovie));
    let mut frames = vec![frame(0.0), frame(0.1)];
    frames[1].box_lengths = (6.0, 9.0);
    let err = write_gif_to(frames, &options(), Vec::new(), |_, _| {}).unwrap_err();
    assert!(
        matches!(err, RenderError::FrameSizeChanged { index: 1, .. }),
        "{err}"
    );
}

#[test]
fn mp4_needs_ffmpeg() {
    let frames: Vec<Frame> = (0..3).map(|k| frame(0.1 * k as f64)).collect();
    let path = std::env::temp_dir().join(format!("rheodisk-render-{}.mp4", std::process::id()));
    let result = write_mp4(&frames[..], &options(), &path, |_, _| {});
    if ffmpeg_available() {
        let info = result.unwrap();
        assert_eq!(info.frames, 3);
        assert!(std::fs::metadata(&path).unwrap().len() > 0);
        std::fs::remove_file(&path).unwrap();
    } else {
        let err = result.unwrap_err();
        assert!(matches!(err, RenderError::FfmpegNotFound), "{err}");
        assert!(err.to_string().contains("ffmpeg is not on PATH"));
    }
}
