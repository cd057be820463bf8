//! Movies: frames read one batch at a time from a [`FrameSource`], rendered
//! (and for GIF quantised) in parallel, then written in order, so memory
//! stays bounded by the batch size whatever the length of the movie.

use crate::raster::{Image, render};
use crate::{RenderError, RenderOptions};
use rayon::prelude::*;
use rheodisk_traj::Frame;
use std::ffi::OsStr;
use std::fs::File;
use std::io::{BufWriter, Read, Write};
use std::path::Path;
use std::process::{Child, Command, Stdio};

/// Where the frames of a movie come from: a count and a way to get frame
/// `index`, read lazily (frames are asked for in increasing order, each
/// once).
pub trait FrameSource {
    /// What reading a frame can fail with.
    type Error: std::error::Error + Send + Sync + 'static;

    /// Number of frames.
    fn len(&self) -> usize;

    /// True when there are no frames.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Frame `index` (`index < len()`).
    fn frame(&mut self, index: usize) -> Result<Frame, Self::Error>;
}

impl FrameSource for &[Frame] {
    type Error = std::convert::Infallible;

    fn len(&self) -> usize {
        <[Frame]>::len(self)
    }

    fn frame(&mut self, index: usize) -> Result<Frame, Self::Error> {
        Ok(self[index].clone())
    }
}

impl FrameSource for Vec<Frame> {
    type Error = std::convert::Infallible;

    fn len(&self) -> usize {
        Vec::len(self)
    }

    fn frame(&mut self, index: usize) -> Result<Frame, Self::Error> {
        Ok(self[index].clone())
    }
}

impl<S: FrameSource + ?Sized> FrameSource for &mut S {
    type Error = S::Error;

    fn len(&self) -> usize {
        (**self).len()
    }

    fn frame(&mut self, index: usize) -> Result<Frame, Self::Error> {
        (**self).frame(index)
    }
}

/// A [`FrameSource`] made of a count and a closure; see [`from_fn`].
#[derive(Debug, Clone)]
pub struct FnSource<F> {
    count: usize,
    read: F,
}

/// A frame source of `count` frames, frame `i` given by `read(i)`: for
/// example a closure that reads frame `i` of a trajectory file.
pub fn from_fn<F, E>(count: usize, read: F) -> FnSource<F>
where
    F: FnMut(usize) -> Result<Frame, E>,
{
    FnSource { count, read }
}

impl<F, E> FrameSource for FnSource<F>
where
    F: FnMut(usize) -> Result<Frame, E>,
    E: std::error::Error + Send + Sync + 'static,
{
    type Error = E;

    fn len(&self) -> usize {
        self.count
    }

    fn frame(&mut self, index: usize) -> Result<Frame, E> {
        (self.read)(index)
    }
}

/// Options of a movie.
#[derive(Debug, Clone, PartialEq)]
pub struct MovieOptions {
    /// How each frame is drawn (fix [`RenderOptions::color_range`] for the
    /// continuous colour modes, or every frame scales its own colours).
    pub render: RenderOptions,
    /// Frames per second (GIF rounds the delay to hundredths of a second,
    /// at least 0.02 s).
    pub fps: f64,
    /// GIF colour quantisation (NeuQuant) speed, 1 (best, slowest) to 30.
    pub gif_speed: i32,
    /// Frames rendered at once; 0 means twice the number of threads.
    pub batch: usize,
}

impl Default for MovieOptions {
    /// 10 frames per second, quantisation speed 10, automatic batch.
    fn default() -> Self {
        MovieOptions {
            render: RenderOptions::default(),
            fps: 10.0,
            gif_speed: 10,
            batch: 0,
        }
    }
}

/// What a movie writer produced.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MovieInfo {
    /// Frames written.
    pub frames: usize,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels (MP4 pads width and height to even numbers).
    pub height: u32,
}

/// A rendered frame's size and its prepared form.
type Rendered<T> = ((u32, u32), T);

/// Reads, renders and `prepare`s the frames in parallel batches, hands them
/// to `sink` in order, checks that every frame has the first one's size.
fn run<S, T, P, K>(
    mut source: S,
    options: &MovieOptions,
    prepare: P,
    mut sink: K,
    mut progress: impl FnMut(usize, usize),
) -> Result<MovieInfo, RenderError>
where
    S: FrameSource,
    T: Send,
    P: Fn(Image) -> Result<T, RenderError> + Sync,
    K: FnMut(usize, (u32, u32), T) -> Result<(), RenderError>,
{
    let total = source.len();
    if total == 0 {
        return Err(RenderError::EmptyMovie);
    }
    let batch = if options.batch > 0 {
        options.batch
    } else {
        2 * rayon::current_num_threads()
    };
    let mut size = None;
    let mut start = 0;
    while start < total {
        let end = (start + batch).min(total);
        let frames = (start..end)
            .map(|index| {
                source.frame(index).map_err(|e| RenderError::Source {
                    index,
                    source: Box::new(e),
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let done: Vec<Result<Rendered<T>, RenderError>> = frames
            .par_iter()
            .map(|f| {
                let img = render(f, &options.render)?;
                let wh = (img.width(), img.height());
                Ok((wh, prepare(img)?))
            })
            .collect();
        drop(frames);
        for (k, item) in done.into_iter().enumerate() {
            let index = start + k;
            let (wh, t) = item?;
            let expected = *size.get_or_insert(wh);
            if wh != expected {
                return Err(RenderError::FrameSizeChanged {
                    index,
                    expected,
                    found: wh,
                });
            }
            sink(index, wh, t)?;
            progress(index + 1, total);
        }
        start = end;
    }
    let (width, height) = size.unwrap_or((0, 0));
    Ok(MovieInfo {
        frames: total,
        width,
        height,
    })
}

fn gif_side(width: u32, height: u32) -> Result<(u16, u16), RenderError> {
    match (u16::try_from(width), u16::try_from(height)) {
        (Ok(w), Ok(h)) => Ok((w, h)),
        _ => Err(RenderError::TooLarge {
            width,
            height,
            format: "GIF",
            max: u16::MAX as u32,
        }),
    }
}

/// Writes the frames of `source` as an animated GIF (looping) into `w`.
/// `progress(done, total)` is called after each frame written.
pub fn write_gif_to<S: FrameSource, W: Write>(
    source: S,
    options: &MovieOptions,
    w: W,
    progress: impl FnMut(usize, usize),
) -> Result<MovieInfo, RenderError> {
    let delay = (100.0 / options.fps).round().clamp(2.0, u16::MAX as f64) as u16;
    let speed = options.gif_speed.clamp(1, 30);
    let prepare = |img: Image| {
        let (gw, gh) = gif_side(img.width(), img.height())?;
        let mut frame = gif::Frame::from_rgb_speed(gw, gh, img.as_raw(), speed);
        frame.delay = delay;
        Ok(frame)
    };
    let mut w = Some(w);
    let mut encoder: Option<gif::Encoder<W>> = None;
    let sink = |_index, (width, height), frame: gif::Frame<'static>| {
        if encoder.is_none() {
            let (gw, gh) = gif_side(width, height)?;
            let out = w.take().expect("the writer is taken once");
            let mut e = gif::Encoder::new(out, gw, gh, &[])?;
            e.set_repeat(gif::Repeat::Infinite)?;
            encoder = Some(e);
        }
        if let Some(e) = encoder.as_mut() {
            e.write_frame(&frame)?;
        }
        Ok(())
    };
    let info = run(source, options, prepare, sink, progress)?;
    if let Some(e) = encoder {
        e.into_inner()?.flush()?;
    }
    Ok(info)
}

/// Writes the frames of `source` as an animated GIF file (looping).
/// `progress(done, total)` is called after each frame written.
///
/// ```no_run
/// # fn read_frame(i: usize) -> std::io::Result<rheodisk_render::Frame> { unimplemented!() }
/// use rheodisk_render::{MovieOptions, from_fn, write_gif};
/// let source = from_fn(100, read_frame);
/// write_gif(source, &MovieOptions::default(), "shear.gif", |done, total| {
///     eprintln!("{done}/{total}");
/// })?;
/// # Ok::<(), rheodisk_render::RenderError>(())
/// ```
pub fn write_gif<S: FrameSource>(
    source: S,
    options: &MovieOptions,
    path: impl AsRef<Path>,
    progress: impl FnMut(usize, usize),
) -> Result<MovieInfo, RenderError> {
    let path = path.as_ref();
    let file = File::create(path).map_err(|source| RenderError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    write_gif_to(source, options, BufWriter::new(file), progress)
}

/// True when an `ffmpeg` that runs is on `PATH` (needed by [`write_mp4`]).
pub fn ffmpeg_available() -> bool {
    program_runs(OsStr::new("ffmpeg"))
}

fn program_runs(program: &OsStr) -> bool {
    Command::new(program)
        .arg("-version")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// A running ffmpeg and the thread collecting its standard error.
struct Encoder {
    child: Child,
    stderr: std::thread::JoinHandle<String>,
}

impl Encoder {
    fn spawn(
        program: &OsStr,
        (w, h): (u32, u32),
        fps: f64,
        path: &Path,
    ) -> Result<Encoder, RenderError> {
        let mut child = Command::new(program)
            .args([
                "-y",
                "-loglevel",
                "error",
                "-f",
                "rawvideo",
                "-pix_fmt",
                "rgb24",
            ])
            .arg("-s")
            .arg(format!("{w}x{h}"))
            .arg("-r")
            .arg(format!("{fps}"))
            .args(["-i", "-", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"])
            .args(["-pix_fmt", "yuv420p"])
            .arg(path)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| match e.kind() {
                std::io::ErrorKind::NotFound => RenderError::FfmpegNotFound,
                _ => RenderError::Stream(e),
            })?;
        let mut err = child.stderr.take().expect("stderr is piped");
        let stderr = std::thread::spawn(move || {
            let mut s = String::new();
            let _ = err.read_to_string(&mut s);
            s
        });
        Ok(Encoder { child, stderr })
    }

    /// Waits for ffmpeg; its failure (with the end of its standard error)
    /// is an error.
    fn finish(mut self) -> Result<(), RenderError> {
        drop(self.child.stdin.take());
        let status = self.child.wait()?;
        let stderr = self.stderr.join().unwrap_or_default();
        if status.success() {
            Ok(())
        } else {
            let tail: String = {
                let chars: Vec<char> = stderr.trim().chars().collect();
                chars[chars.len().saturating_sub(2000)..].iter().collect()
            };
            Err(RenderError::Ffmpeg {
                status,
                stderr: tail,
            })
        }
    }
}

/// Writes the frames of `source` as an MP4 file (H.264 or ffmpeg's default
/// for `.mp4`, `yuv420p`, sides padded to even numbers) by piping raw RGB
/// frames to `ffmpeg`. `progress(done, total)` is called after each frame.
///
/// # Errors
/// [`RenderError::FfmpegNotFound`] when `ffmpeg` is not on `PATH`;
/// [`RenderError::Ffmpeg`] when it fails.
pub fn write_mp4<S: FrameSource>(
    source: S,
    options: &MovieOptions,
    path: impl AsRef<Path>,
    progress: impl FnMut(usize, usize),
) -> Result<MovieInfo, RenderError> {
    write_mp4_with(
        OsStr::new("ffmpeg"),
        source,
        options,
        path.as_ref(),
        progress,
    )
}

fn write_mp4_with<S: FrameSource>(
    program: &OsStr,
    source: S,
    options: &MovieOptions,
    path: &Path,
    progress: impl FnMut(usize, usize),
) -> Result<MovieInfo, RenderError> {
    if !program_runs(program) {
        return Err(RenderError::FfmpegNotFound);
    }
    let fps = if options.fps > 0.0 && options.fps.is_finite() {
        options.fps
    } else {
        10.0
    };
    let mut encoder: Option<Encoder> = None;
    let sink = |_index, wh, img: Image| {
        if encoder.is_none() {
            encoder = Some(Encoder::spawn(program, wh, fps, path)?);
        }
        let enc = encoder.as_mut().expect("spawned above");
        let stdin = enc.child.stdin.as_mut().expect("stdin is piped");
        if let Err(e) = stdin.write_all(img.as_raw()) {
            // ffmpeg stopped reading: its own error says why.
            if let Some(enc) = encoder.take() {
                enc.finish()?;
            }
            return Err(RenderError::Stream(e));
        }
        Ok(())
    };
    let result = run(source, options, Ok, sink, progress);
    match (result, encoder) {
        (Ok(info), Some(enc)) => {
            enc.finish()?;
            Ok(info)
        }
        (Ok(info), None) => Ok(info),
        (Err(e), Some(mut enc)) => {
            // Stop ffmpeg; the rendering error is the one to report.
            let _ = enc.child.kill();
            let _ = enc.finish();
            Err(e)
        }
        (Err(e), None) => Err(e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_program_is_reported_as_ffmpeg_not_found() {
        let frames = vec![Frame::default()];
        let err = write_mp4_with(
            OsStr::new("rheodisk-no-such-program"),
            frames,
            &MovieOptions::default(),
            Path::new("/nonexistent/out.mp4"),
            |_, _| {},
        )
        .unwrap_err();
        assert!(matches!(err, RenderError::FfmpegNotFound), "{err}");
        assert!(err.to_string().contains("not on PATH"));
    }
}
