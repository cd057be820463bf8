//! Pictures and movies of sheared disk packings.
//!
//! A [`Frame`] is drawn as the rectangle `[0, L_x) x [0, L_y)` of the
//! Lees-Edwards box: positions wrapped `x mod L_x`, and every disk that
//! crosses an edge drawn again at its periodic images (`x ± L_x`; across the
//! `y` edges at `x ∓ xy, y ± L_y`), clipped to the box, so the picture is
//! seamless. Disks are drawn to scale; the contact network is drawn as lines
//! between centres (repulsive contacts, `r < d_ij`, thick and black;
//! attractive ones, `d_ij <= r < (1 + range) d_ij`, thinner and reddish
//! purple). Disks are coloured by species, contact number, speed or
//! non-affine velocity ([`ColorMode`]), with a legend or colour bar and a
//! caption with the strain, `N`, and `phi`, `u` when logged.
//!
//! - [`render`] gives an RGB [`Image`] ([`Image::write_png`] saves it);
//!   [`render_svg`] gives the same picture as SVG text; [`write_png`] and
//!   [`write_svg`] do both steps.
//! - [`write_gif`] and [`write_mp4`] make movies from any [`FrameSource`]
//!   (a slice of frames, or [`from_fn`] around a lazy trajectory reader),
//!   rendering frames in parallel in bounded batches.
//! - [`find_contacts`] is the contact search (cell list, Lees-Edwards minimum
//!   image) the pictures use.
//!
//! Text is set in the bundled DejaVu Sans (no system fonts needed).

#![warn(missing_docs)]

mod colour;
mod contacts;
mod movie;
mod options;
mod raster;
mod scene;
mod svg;

pub use colour::{Rgb, palette};
pub use contacts::{Contact, ContactKind, find_contacts, find_contacts_all_pairs};
pub use movie::{
    FnSource, FrameSource, MovieInfo, MovieOptions, ffmpeg_available, from_fn, write_gif,
    write_gif_to, write_mp4,
};
pub use options::{ColorMode, RenderOptions};
pub use raster::{Image, render, write_png};
pub use rheodisk_traj::Frame;
pub use scene::Layout;
pub use svg::{render_svg, write_svg};

use std::path::PathBuf;

/// What can go wrong while drawing a frame or making a movie.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// A colour-mode name that is not one of [`ColorMode::NAMES`].
    #[error("unknown colour mode {given:?}; allowed: {}", allowed.join(", "))]
    UnknownColorMode {
        /// The name given.
        given: String,
        /// The names allowed.
        allowed: &'static [&'static str],
    },
    /// The colour mode needs velocities and the frame has none.
    #[error("colour mode {mode} needs velocities and the frame has none")]
    MissingVelocities {
        /// The colour mode asked for.
        mode: ColorMode,
    },
    /// The non-affine mode needs the shear rate: neither logged as
    /// `shear_rate` nor given in [`RenderOptions::shear_rate`].
    #[error("colour mode nonaffine needs the shear rate: not logged as shear_rate, not given")]
    MissingShearRate,
    /// A frame without disks.
    #[error("the frame has no disks")]
    EmptyFrame,
    /// A movie without frames.
    #[error("the movie has no frames")]
    EmptyMovie,
    /// An image width too small to draw anything.
    #[error("image width {width} px is too small (at least {min} px)")]
    TooSmall {
        /// Width asked for.
        width: u32,
        /// Smallest width accepted.
        min: u32,
    },
    /// The image is larger than a format allows.
    #[error("image of {width} x {height} px is larger than {format} allows ({max} px a side)")]
    TooLarge {
        /// Width.
        width: u32,
        /// Height.
        height: u32,
        /// The format (`GIF`, or `raster` for the overall limit).
        format: &'static str,
        /// Largest side allowed.
        max: u32,
    },
    /// Box lengths that are not positive and finite.
    #[error("box lengths ({lx}, {ly}) are not positive and finite")]
    BadBox {
        /// `L_x`.
        lx: f64,
        /// `L_y`.
        ly: f64,
    },
    /// A per-disk array whose length differs from the number of positions.
    #[error("frame field {field} has {found} entries for {expected} disks")]
    LengthMismatch {
        /// Name of the field.
        field: &'static str,
        /// Number of disks.
        expected: usize,
        /// Entries found.
        found: usize,
    },
    /// A non-finite position or diameter.
    #[error("disk {index} has a non-finite or negative position or diameter")]
    NonFinite {
        /// Index of the disk.
        index: usize,
    },
    /// A movie frame whose image size differs from the first frame's (the
    /// box changed shape).
    #[error("movie frame {index} is {found:?} px, the first frame was {expected:?} px")]
    FrameSizeChanged {
        /// Index of the frame.
        index: usize,
        /// Size of the first frame.
        expected: (u32, u32),
        /// Size of this frame.
        found: (u32, u32),
    },
    /// The frame source failed to give frame `index`.
    #[error("could not read movie frame {index}: {source}")]
    Source {
        /// Index of the frame.
        index: usize,
        /// The source's error.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// `ffmpeg` is not on `PATH` (MP4 needs it).
    #[error("ffmpeg is not on PATH: install it to write MP4 (GIF needs nothing)")]
    FfmpegNotFound,
    /// `ffmpeg` ran and failed.
    #[error("ffmpeg failed ({status}): {stderr}")]
    Ffmpeg {
        /// Its exit status.
        status: std::process::ExitStatus,
        /// The end of what it wrote to standard error.
        stderr: String,
    },
    /// Text could not be drawn (font or backend failure).
    #[error("could not draw text: {0}")]
    Text(String),
    /// PNG encoding failed.
    #[error("PNG encoding failed: {0}")]
    Png(#[from] png::EncodingError),
    /// GIF encoding failed.
    #[error("GIF encoding failed: {0}")]
    Gif(#[from] gif::EncodingError),
    /// Reading or writing a file failed.
    #[error("I/O error on {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// Writing to a stream failed.
    #[error("I/O error: {0}")]
    Stream(#[from] std::io::Error),
}
