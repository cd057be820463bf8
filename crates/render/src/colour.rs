//! Colours: the fixed palette (Okabe-Ito, safe for the common colour-vision
//! deficiencies) and the colour maps (viridis; Paul Tol's blue-red diverging
//! map; a discrete map for contact numbers).

/// An RGB colour, 8 bits a channel.
pub type Rgb = [u8; 3];

/// The fixed colours of the pictures.
pub mod palette {
    use super::Rgb;

    /// Small disks (Okabe-Ito sky blue).
    pub const SMALL: Rgb = [86, 180, 233];
    /// Large disks (Okabe-Ito orange).
    pub const LARGE: Rgb = [230, 159, 0];
    /// Wall disks (grey).
    pub const WALL: Rgb = [128, 128, 128];
    /// Disks of further types, by type index beyond the named ones
    /// (Okabe-Ito bluish green, yellow, blue, vermillion).
    pub const OTHER: [Rgb; 4] = [[0, 158, 115], [240, 228, 66], [0, 114, 178], [213, 94, 0]];
    /// Lines of repulsive contacts (overlaps).
    pub const REPULSIVE: Rgb = [0, 0, 0];
    /// Lines of attractive contacts (inside the attractive shell; Okabe-Ito
    /// reddish purple).
    pub const ATTRACTIVE: Rgb = [204, 121, 167];
    /// Default background, inside the box and around it.
    pub const BACKGROUND: Rgb = [255, 255, 255];
    /// Box outline, text and frame of the colour bar.
    pub const INK: Rgb = [40, 40, 40];
}

/// Linear interpolation through evenly spaced control colours, `t` in `[0, 1]`.
fn interpolate(stops: &[Rgb], t: f64) -> Rgb {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.5
    };
    let s = t * (stops.len() - 1) as f64;
    let k = (s.floor() as usize).min(stops.len() - 2);
    let f = s - k as f64;
    let mut out = [0u8; 3];
    for c in 0..3 {
        let a = stops[k][c] as f64;
        let b = stops[k + 1][c] as f64;
        out[c] = (a + (b - a) * f).round() as u8;
    }
    out
}

/// Viridis control points (perceptually uniform, monotone lightness).
const VIRIDIS: [Rgb; 9] = [
    [68, 1, 84],
    [71, 44, 122],
    [59, 81, 139],
    [44, 113, 142],
    [33, 144, 141],
    [39, 173, 129],
    [92, 200, 99],
    [170, 220, 50],
    [253, 231, 37],
];

/// Paul Tol's blue-white-red diverging map (BuRd), blue for negative.
const DIVERGING: [Rgb; 9] = [
    [33, 102, 172],
    [67, 147, 195],
    [146, 197, 222],
    [209, 229, 240],
    [247, 247, 247],
    [253, 219, 199],
    [244, 165, 130],
    [214, 96, 77],
    [178, 24, 43],
];

/// Viridis at `t` in `[0, 1]`.
pub(crate) fn viridis(t: f64) -> Rgb {
    interpolate(&VIRIDIS, t)
}

/// The diverging map at `t` in `[0, 1]` (`0.5` is white).
pub(crate) fn diverging(t: f64) -> Rgb {
    interpolate(&DIVERGING, t)
}

/// Number of classes of the contact-number map: `0, 1, ..., 5, 6+`.
pub(crate) const CONTACT_CLASSES: usize = 7;

/// Colour of contact number `z` (`6` and more share a colour): grey for
/// rattlers (`z = 0`), then viridis from dark to light.
pub(crate) fn contact_colour(z: u32) -> Rgb {
    let k = (z as usize).min(CONTACT_CLASSES - 1);
    if k == 0 {
        [200, 200, 200]
    } else {
        viridis(0.1 + 0.9 * (k - 1) as f64 / (CONTACT_CLASSES - 2) as f64)
    }
}

/// `c` darkened by `f` (`0` unchanged, `1` black), for disk outlines.
pub(crate) fn darken(c: Rgb, f: f64) -> Rgb {
    let g = 1.0 - f;
    [
        (c[0] as f64 * g).round() as u8,
        (c[1] as f64 * g).round() as u8,
        (c[2] as f64 * g).round() as u8,
    ]
}

/// `#rrggbb`.
pub(crate) fn hex(c: Rgb) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn maps_hit_their_ends_and_middle() {
        assert_eq!(viridis(0.0), VIRIDIS[0]);
        assert_eq!(viridis(1.0), VIRIDIS[8]);
        assert_eq!(viridis(2.0), VIRIDIS[8]);
        assert_eq!(diverging(0.5), [247, 247, 247]);
        assert_eq!(contact_colour(9), contact_colour(6));
        assert_ne!(contact_colour(5), contact_colour(6));
        assert_eq!(hex([255, 0, 16]), "#ff0010");
    }
}
