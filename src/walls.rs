//! Rough walls cut from a packing.
//!
//! A relaxed (or sheared) periodic packing in a box `L_x x H` becomes a
//! channel: the disks whose centres lie below `t` (the wall thickness) form
//! the bottom wall, those at or above `H - t` the top wall, both frozen in
//! their disordered configuration. The walls' planes are `y_b = t` and
//! `y_t = H - t`, so the channel's height, the `l_y` of
//! `gammadot_w = v_w / l_y`, is `H - 2t`: the distance between the planes
//! that bound the mobile disks' centres at the cut. The box grows by an empty
//! gap above the top wall, wider than the neighbour list's range, so that the
//! periodic image of the bottom wall never meets the top wall.

use crate::config::ConfigError;
use rheodisk_boundary::{BoundaryError, Walls};
use rheodisk_integrate::{BOTTOM_WALL, MOBILE, Particles, TOP_WALL};

/// The channel cut from `particles` in the periodic box `(lx, h)`: the
/// particles with their wall tags and the walls, in a box of height
/// `h + gap`. `range` is the largest interaction range of a pair; the wall
/// must be at least that thick (`thickness >= range`), so that no mobile
/// disk reaches past a wall, and `gap` must exceed the neighbour list's
/// range. Positions must be wrapped into `[0, h)`.
pub fn cut_channel(
    mut particles: Particles,
    (lx, h): (f64, f64),
    thickness: f64,
    range: f64,
    gap: f64,
) -> Result<(Particles, Walls), crate::Error> {
    if !(thickness.is_finite() && thickness >= range) {
        return Err(ConfigError::out_of_range(
            "boundary.Walls.thickness",
            thickness,
            format!("at least the largest interaction range, {range:.4} (units of d_s)"),
        )
        .into());
    }
    if !(2.0 * thickness + 2.0 * range < h) {
        return Err(ConfigError::out_of_range(
            "boundary.Walls.thickness",
            thickness,
            format!(
                "below (L_y - 2 range) / 2 = {:.4}: the channel between the walls must be wider than two interaction ranges (or make the box taller: system.aspect)",
                0.5 * (h - 2.0 * range)
            ),
        )
        .into());
    }
    let (bottom, top) = (thickness, h - thickness);
    particles.wall = particles
        .pos
        .iter()
        .map(|r| {
            if r.y < bottom {
                BOTTOM_WALL
            } else if r.y >= top {
                TOP_WALL
            } else {
                MOBILE
            }
        })
        .collect();
    for v in &mut particles.vel {
        *v = rheodisk_boundary::Vec2::zeros();
    }
    let walls = Walls::new(lx, h + gap, bottom, top).map_err(|e: BoundaryError| e)?;
    Ok((particles, walls))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rheodisk_boundary::Vec2;

    #[test]
    fn the_cut_tags_by_height_and_rejects_thin_walls() {
        let pos: Vec<Vec2> = (0..20).map(|k| Vec2::new(0.5, 0.5 + k as f64)).collect();
        let p = Particles::at_rest(pos, vec![1.0; 20]);
        let (p, w) = cut_channel(p.clone(), (3.0, 20.0), 2.0, 1.1, 3.0).unwrap();
        let tags: Vec<u8> = p.wall.clone();
        assert_eq!(&tags[..2], &[BOTTOM_WALL; 2]);
        assert_eq!(&tags[18..], &[TOP_WALL; 2]);
        assert!(tags[2..18].iter().all(|&t| t == MOBILE));
        assert_eq!((w.bottom(), w.top(), w.l_y()), (2.0, 18.0, 16.0));
        let err = cut_channel(p, (3.0, 20.0), 1.0, 1.1, 3.0)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("boundary.Walls.thickness") && err.contains("1.1"),
            "{err}"
        );
    }
}
