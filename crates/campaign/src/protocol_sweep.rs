//! The values of a stress-sweep point: its direction and its list of
//! stresses ([`crate::protocol::Protocol::StressSweep`]).

use serde::{Deserialize, Serialize};

/// Most stresses of a stress sweep.
pub const MAX_SWEEP_STRESSES: usize = 32;

/// The stresses of one stress-sweep run, in the order they run: a list of
/// at most [`MAX_SWEEP_STRESSES`] (a value, so that a point is `Copy`);
/// it reads as a slice and serialises as a list.
#[derive(Clone, Copy, PartialEq)]
pub struct Stresses {
    values: [f64; MAX_SWEEP_STRESSES],
    len: usize,
}

impl Stresses {
    /// The first [`MAX_SWEEP_STRESSES`] of `values` (validated campaigns
    /// have no more).
    pub fn new(values: &[f64]) -> Self {
        let len = values.len().min(MAX_SWEEP_STRESSES);
        let mut out = [0.0; MAX_SWEEP_STRESSES];
        out[..len].copy_from_slice(&values[..len]);
        Self { values: out, len }
    }
}

impl std::ops::Deref for Stresses {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        &self.values[..self.len]
    }
}

impl std::fmt::Debug for Stresses {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

impl Serialize for Stresses {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        (**self).serialize(s)
    }
}

impl<'de> Deserialize<'de> for Stresses {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Vec::<f64>::deserialize(d)?;
        if v.len() > MAX_SWEEP_STRESSES {
            return Err(serde::de::Error::custom(format!(
                "at most {MAX_SWEEP_STRESSES} stresses"
            )));
        }
        Ok(Self::new(&v))
    }
}

/// The direction of a stress sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// Increasing stresses from a quiescent packing: the static yield stress.
    Up,
    /// Decreasing stresses from flow at the largest: the dynamic yield stress.
    Down,
}

impl Direction {
    /// `up` or `down`, as in ids and the table's `direction` column.
    pub fn name(self) -> &'static str {
        match self {
            Direction::Up => "up",
            Direction::Down => "down",
        }
    }
}
