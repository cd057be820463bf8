//! `rheodisk render`, `rheodisk movie` and `rheodisk export`: pictures,
//! movies and format conversion of configurations and trajectories.

use anyhow::{Context, Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use rheodisk::trajectory::Frames;
use rheodisk_render::{ColorMode, MovieOptions, RenderOptions};
use std::path::{Path, PathBuf};

/// What a picture shows (shared by `render` and `movie`).
#[derive(Args, Debug, Clone)]
pub struct LookArgs {
    /// Colour of the disks: species, contacts, speed or nonaffine.
    #[arg(long, default_value = "species")]
    pub color: String,
    /// Width of the picture in pixels.
    #[arg(long, default_value_t = 800)]
    pub width: u32,
    /// Leave out the contact network.
    #[arg(long)]
    pub no_contacts: bool,
    /// Relative attraction range beyond contact that counts as an
    /// attractive contact (default: as logged in the frame, 2u).
    #[arg(long, allow_negative_numbers = true)]
    pub range: Option<f64>,
    /// Colour scale `LOW,HIGH` for speed and nonaffine (default: each
    /// frame's own; a movie takes the range of its first frame).
    #[arg(
        long,
        value_delimiter = ',',
        num_args = 2,
        allow_negative_numbers = true
    )]
    pub color_range: Option<Vec<f64>>,
}

impl LookArgs {
    fn options(&self) -> Result<RenderOptions> {
        let color_mode: ColorMode = self.color.parse()?;
        if let Some(r) = self.range
            && !(r.is_finite() && r >= 0.0)
        {
            bail!("--range {r}: a relative range, finite and >= 0");
        }
        if self.width < 32 || self.width > 16384 {
            bail!("--width {}: 32 to 16384 pixels", self.width);
        }
        let color_range = match self.color_range.as_deref() {
            Some(&[lo, hi]) if lo.is_finite() && hi.is_finite() && lo < hi => Some((lo, hi)),
            Some(v) => bail!("--color-range {v:?}: two finite numbers LOW,HIGH with LOW < HIGH"),
            None => None,
        };
        Ok(RenderOptions {
            width: self.width,
            color_mode,
            show_contacts: !self.no_contacts,
            attraction_range: self.range,
            color_range,
            ..RenderOptions::default()
        })
    }
}

/// `rheodisk render`.
#[derive(Args, Debug)]
pub struct RenderArgs {
    /// A GSD or extended-XYZ trajectory, a LAMMPS data file, or a run folder
    /// (its final state; with --frame, a frame of its trajectory).
    pub file: PathBuf,
    /// The frame (negative: from the end).
    #[arg(long, allow_negative_numbers = true)]
    pub frame: Option<i64>,
    /// Output picture, .png or .svg (default: FILE's name with .png).
    #[arg(short, long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub look: LookArgs,
}

/// `rheodisk movie`.
#[derive(Args, Debug)]
pub struct MovieArgs {
    /// A GSD or extended-XYZ trajectory, or a run folder with one.
    pub file: PathBuf,
    /// Output movie: .gif (always) or .mp4 (needs ffmpeg on PATH).
    #[arg(short, long)]
    pub out: PathBuf,
    /// Frames per second.
    #[arg(long, default_value_t = 10.0)]
    pub fps: f64,
    /// Every k-th frame of the trajectory.
    #[arg(long, default_value_t = 1)]
    pub every: usize,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    #[command(flatten)]
    pub look: LookArgs,
}

/// `rheodisk export`.
#[derive(Args, Debug)]
pub struct ExportArgs {
    /// A run folder (its final state), a GSD or extended-XYZ trajectory, or
    /// a LAMMPS data file.
    pub file: PathBuf,
    /// The frame of a trajectory (negative: from the end; default the last).
    #[arg(long, allow_negative_numbers = true)]
    pub frame: Option<i64>,
    /// Output: .data or .lmp (LAMMPS data file, atom style sphere), .gsd or
    /// .xyz.
    #[arg(short, long)]
    pub out: PathBuf,
}

fn extension(path: &Path) -> String {
    path.extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase()
}

fn open(path: &Path, frame: Option<i64>) -> Result<Frames> {
    if !path.exists() {
        bail!("{}: no such file or run folder", path.display());
    }
    Frames::open(path, frame.is_some()).with_context(|| format!("reading {}", path.display()))
}

pub fn render(args: &RenderArgs) -> Result<()> {
    let options = args.look.options()?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.file.with_extension("png"));
    let ext = extension(&out);
    if !matches!(ext.as_str(), "png" | "svg") {
        bail!("--out {}: a .png or .svg file", out.display());
    }
    let frames = open(&args.file, args.frame)?;
    let i = frames.index(args.frame.unwrap_or(-1))?;
    let frame = frames.frame(i)?;
    if ext == "svg" {
        rheodisk_render::write_svg(&frame, &options, &out)?;
    } else {
        rheodisk_render::write_png(&frame, &options, &out)?;
    }
    let strain = frame
        .logged("strain")
        .map_or(String::new(), |s| format!(", strain {s:.4}"));
    println!(
        "{}: frame {i} of {}, {} disks{strain}",
        out.display(),
        frames.len(),
        frame.len()
    );
    Ok(())
}

pub fn movie(args: &MovieArgs) -> Result<()> {
    let mut options = args.look.options()?;
    let ext = extension(&args.out);
    let mp4 = match ext.as_str() {
        "gif" => false,
        "mp4" => true,
        _ => bail!("--out {}: a .gif or .mp4 file", args.out.display()),
    };
    if mp4 && !rheodisk_render::ffmpeg_available() {
        bail!(
            "--out {}: an MP4 needs ffmpeg on PATH (apt-get install ffmpeg), or write a .gif",
            args.out.display()
        );
    }
    if !(args.fps.is_finite() && args.fps > 0.0 && args.fps <= 100.0) {
        bail!("--fps {}: 0 < fps <= 100", args.fps);
    }
    if args.every == 0 {
        bail!("--every 0: every k-th frame, k >= 1");
    }
    let frames = open(&args.file, Some(-1))?;
    if matches!(frames, Frames::List(ref v) if v.len() < 2) && args.file.is_dir() {
        bail!(
            "{}: no trajectory in this run folder (run.trajectory: Some((every: 0.05, format: Gsd)))",
            args.file.display()
        );
    }
    let picked: Vec<usize> = (0..frames.len()).step_by(args.every).collect();
    if picked.is_empty() {
        bail!("{}: no frames", args.file.display());
    }
    // One colour scale for the whole movie: the first frame's, unless given.
    if options.color_range.is_none()
        && matches!(options.color_mode, ColorMode::Speed | ColorMode::Nonaffine)
    {
        options.color_range = Some(scale_of(&frames.frame(picked[0])?, &options)?);
    }
    let movie = MovieOptions {
        render: options,
        fps: args.fps,
        ..MovieOptions::default()
    };
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::new(picked.len() as u64);
        b.set_style(
            ProgressStyle::with_template("rendering [{bar:30}] {pos}/{len} frames, ETA {eta}")
                .expect("valid template")
                .progress_chars("=> "),
        );
        b
    };
    let source = rheodisk_render::from_fn(picked.len(), |k| frames.frame(picked[k]));
    let progress = |done: usize, _total: usize| bar.set_position(done as u64);
    let info = if mp4 {
        rheodisk_render::write_mp4(source, &movie, &args.out, progress)?
    } else {
        rheodisk_render::write_gif(source, &movie, &args.out, progress)?
    };
    bar.finish_and_clear();
    println!(
        "{}: {} frames, {}x{} px, {} fps",
        args.out.display(),
        info.frames,
        info.width,
        info.height,
        args.fps
    );
    Ok(())
}

/// The colour scale of speed or nonaffine velocity over `frame`: `[0, max]`
/// of the speed, `[-m, m]` of the non-affine `v_x`.
fn scale_of(frame: &rheodisk::traj::Frame, options: &RenderOptions) -> Result<(f64, f64)> {
    let Some(vel) = &frame.vel else {
        bail!(
            "colour mode {} needs velocities and the trajectory has none",
            options.color_mode
        );
    };
    let range = match options.color_mode {
        ColorMode::Speed => {
            let max = vel.iter().map(|v| v[0].hypot(v[1])).fold(0.0, f64::max);
            (0.0, max.max(f64::MIN_POSITIVE))
        }
        _ => {
            let g = frame.logged("shear_rate").unwrap_or(0.0);
            let m = vel
                .iter()
                .zip(&frame.pos)
                .map(|(v, r)| (v[0] - g * r[1]).abs())
                .fold(0.0, f64::max)
                .max(f64::MIN_POSITIVE);
            (-m, m)
        }
    };
    Ok(range)
}

pub fn export(args: &ExportArgs) -> Result<()> {
    let ext = extension(&args.out);
    if !matches!(ext.as_str(), "data" | "lmp" | "gsd" | "xyz") {
        bail!(
            "--out {}: a .data or .lmp (LAMMPS), .gsd or .xyz file",
            args.out.display()
        );
    }
    let frames = open(&args.file, args.frame)?;
    let i = frames.index(args.frame.unwrap_or(-1))?;
    let frame = frames.frame(i)?;
    let path = &args.out;
    match ext.as_str() {
        "gsd" => {
            let mut w = rheodisk::traj::GsdWriter::create(path)?;
            w.write_frame(&frame)?;
        }
        "xyz" => {
            let mut w = rheodisk::traj::XyzWriter::create(path)?;
            w.write_frame(&frame)?;
        }
        _ => rheodisk::traj::write_lammps_data(path, &frame)?,
    }
    println!(
        "{}: frame {i} of {}, {} disks, box {} x {}, tilt {}",
        path.display(),
        frames.len(),
        frame.len(),
        frame.box_lengths.0,
        frame.box_lengths.1,
        frame.tilt
    );
    Ok(())
}
