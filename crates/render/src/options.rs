//! What to draw and how: the colour mode and the options of a picture.

use crate::RenderError;
use crate::colour::{Rgb, palette};
use std::fmt;
use std::str::FromStr;

/// How disks are coloured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ColorMode {
    /// By type: small and large disks in two colours, wall disks grey
    /// (type names `small`, `large`, `wall`; further types get further
    /// colours). A frame without type ids is split by diameter.
    #[default]
    Species,
    /// By contact number `z` (`0, 1, ..., 5, 6+`): [`Frame::contacts`] when
    /// recorded, otherwise counted from the contacts found (repulsive and
    /// attractive).
    ///
    /// [`Frame::contacts`]: rheodisk_traj::Frame::contacts
    Contacts,
    /// By speed `|v|` (viridis, colour bar from 0 to the largest speed or
    /// [`RenderOptions::color_range`]). Needs velocities.
    Speed,
    /// By the non-affine x velocity `v_x - gammadot y` (the streaming
    /// velocity of the lab frame, `y` from the box's bottom edge; diverging
    /// map, symmetric about 0). Needs velocities and the shear rate.
    Nonaffine,
}

impl ColorMode {
    /// The names [`FromStr`] accepts, in the order of the variants.
    pub const NAMES: &'static [&'static str] = &["species", "contacts", "speed", "nonaffine"];

    /// The mode's name (what [`FromStr`] reads back).
    pub fn name(self) -> &'static str {
        match self {
            ColorMode::Species => "species",
            ColorMode::Contacts => "contacts",
            ColorMode::Speed => "speed",
            ColorMode::Nonaffine => "nonaffine",
        }
    }

    /// True for the modes that need velocities.
    pub fn needs_velocities(self) -> bool {
        matches!(self, ColorMode::Speed | ColorMode::Nonaffine)
    }
}

impl fmt::Display for ColorMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(self.name())
    }
}

impl FromStr for ColorMode {
    type Err = RenderError;

    /// Reads a name of [`ColorMode::NAMES`] (ASCII case ignored; `non-affine`
    /// is accepted for `nonaffine`).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "species" => Ok(ColorMode::Species),
            "contacts" => Ok(ColorMode::Contacts),
            "speed" => Ok(ColorMode::Speed),
            "nonaffine" | "non-affine" => Ok(ColorMode::Nonaffine),
            _ => Err(RenderError::UnknownColorMode {
                given: s.to_string(),
                allowed: Self::NAMES,
            }),
        }
    }
}

/// Options of a picture. `Default` gives an 800 px wide picture coloured by
/// species with the contact network, legend and caption.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderOptions {
    /// Width of the image in pixels; the height follows from the box's
    /// aspect ratio plus the caption and legend strips.
    pub width: u32,
    /// How disks are coloured.
    pub color_mode: ColorMode,
    /// Draw the contact network.
    pub show_contacts: bool,
    /// Draw the legend (species, contact numbers) or colour bar (speed,
    /// non-affine velocity) below the box.
    pub show_legend: bool,
    /// Draw the caption (strain, `N`, `phi`, `u`) above the box.
    pub show_caption: bool,
    /// Relative attraction range `2u`: pairs with `1 <= r/d_ij < 1 + range`
    /// are attractive contacts. `None` takes the frame's logged
    /// `attraction_range`, else twice its logged `u`, else 0 (overlaps only).
    pub attraction_range: Option<f64>,
    /// Shear rate for the non-affine mode; `None` takes the frame's logged
    /// `shear_rate`.
    pub shear_rate: Option<f64>,
    /// Value range of the continuous colour maps; `None`: `[0, max |v|]` for
    /// speed, `[-m, m]` with `m` the largest `|v_x - affine|` for non-affine.
    /// Fix it for movies so that colours mean the same in every frame.
    pub color_range: Option<(f64, f64)>,
    /// Background colour inside the box and around it.
    pub background: Rgb,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: 800,
            color_mode: ColorMode::Species,
            show_contacts: true,
            show_legend: true,
            show_caption: true,
            attraction_range: None,
            shear_rate: None,
            color_range: None,
            background: palette::BACKGROUND,
        }
    }
}
