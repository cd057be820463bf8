//! Pair damping: a dissipative force along the line of centres.
//!
//! On `i`, `F = -b(r) [(v_i - v_j') . r_hat] r_hat`, on `j` the opposite, with
//! the lab-frame relative velocity. The damping is linear in the relative
//! velocity, which lets the implicit scheme solve for it exactly; an
//! implementation only says where and how strongly a pair is damped.

use serde::{Deserialize, Serialize};

/// Where a pair is damped and with which coefficient `b` (units `m / time`).
pub trait PairDamping: Copy + Send + Sync + std::fmt::Debug {
    /// Damping coefficient of a pair at distance `r`, contact distance `d_ij`
    /// and interaction range `range`; zero where the pair is not damped.
    fn coefficient(&self, r: f64, d_ij: f64, range: f64) -> f64;
}

/// The reference study's damping: coefficient `b` while the disks overlap
/// (`r < d_ij`), none in the attractive shell.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OverlapDamping {
    /// Damping coefficient `b >= 0`.
    pub b: f64,
}

impl PairDamping for OverlapDamping {
    #[inline(always)]
    fn coefficient(&self, r: f64, d_ij: f64, _range: f64) -> f64 {
        if r < d_ij { self.b } else { 0.0 }
    }
}

/// Damping `b` over the whole interaction range `r < range` (shell included).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FullRangeDamping {
    /// Damping coefficient `b >= 0`.
    pub b: f64,
}

impl PairDamping for FullRangeDamping {
    #[inline(always)]
    fn coefficient(&self, r: f64, _d_ij: f64, range: f64) -> f64 {
        if r < range { self.b } else { 0.0 }
    }
}

/// No damping (conservative dynamics).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct NoDamping;

impl PairDamping for NoDamping {
    #[inline(always)]
    fn coefficient(&self, _r: f64, _d_ij: f64, _range: f64) -> f64 {
        0.0
    }
}
