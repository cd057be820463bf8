//! Start values, fixed values and bounds given by parameter name, as a
//! user writes them (`k=1e-3,n=0.5`, `n=0.1:2`), resolved against the
//! parameter names of a fit.

use crate::error::{ModelError, Result};
use crate::lsq::Bound;
use serde::{Deserialize, Serialize};

/// Per-parameter settings by name. Names not in the fit are errors; a name
/// given twice in one list, or both fixed and bounded, is an error.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ParamSettings {
    /// Starting values (the others from the model's guess).
    pub start: Vec<(String, f64)>,
    /// Values held fixed.
    pub fixed: Vec<(String, f64)>,
    /// Bounds (replacing the model's default bound of that parameter).
    pub bounds: Vec<(String, Bound)>,
}

/// [`ParamSettings`] applied to one fit: full-length vectors.
#[derive(Clone, Debug, PartialEq)]
pub struct Resolved {
    /// Starting point (fixed values in place).
    pub start: Vec<f64>,
    /// Bounds.
    pub bounds: Vec<Bound>,
    /// `Some(v)` for a fixed parameter.
    pub fixed: Vec<Option<f64>>,
}

impl Resolved {
    /// Which parameters are fixed.
    #[must_use]
    pub fn fixed_mask(&self) -> Vec<bool> {
        self.fixed.iter().map(Option::is_some).collect()
    }
}

impl ParamSettings {
    /// Whether nothing is set.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.start.is_empty() && self.fixed.is_empty() && self.bounds.is_empty()
    }

    /// Applies the settings to a fit with parameters `names`, the model's
    /// starting `guess` and default `bounds`.
    ///
    /// # Errors
    /// [`ModelError::UnknownParameter`], [`ModelError::DuplicateParameter`].
    ///
    /// ```
    /// use rheo_models::lsq::Bound;
    /// use rheo_models::params::ParamSettings;
    /// let s = ParamSettings { fixed: vec![("n".into(), 1.0)], ..ParamSettings::default() };
    /// let names = ["k".to_string(), "n".to_string()];
    /// let r = s.resolve(&names, &[0.1, 0.5], &[Bound::FREE; 2]).unwrap();
    /// assert_eq!(r.fixed, vec![None, Some(1.0)]);
    /// assert_eq!(r.start, vec![0.1, 1.0]);
    /// ```
    pub fn resolve(&self, names: &[String], guess: &[f64], bounds: &[Bound]) -> Result<Resolved> {
        let index = |name: &str| -> Result<usize> {
            names
                .iter()
                .position(|n| n == name)
                .ok_or_else(|| ModelError::UnknownParameter {
                    name: name.to_string(),
                    allowed: names.to_vec(),
                })
        };
        let mut out = Resolved {
            start: guess.to_vec(),
            bounds: if bounds.is_empty() {
                vec![Bound::FREE; names.len()]
            } else {
                bounds.to_vec()
            },
            fixed: vec![None; names.len()],
        };
        let mut seen = vec![false; names.len()];
        for (name, v) in &self.start {
            let j = index(name)?;
            if std::mem::replace(&mut seen[j], true) {
                return Err(dup(name, "start"));
            }
            out.start[j] = *v;
        }
        let mut seen_fix = vec![false; names.len()];
        for (name, v) in &self.fixed {
            let j = index(name)?;
            if std::mem::replace(&mut seen_fix[j], true) {
                return Err(dup(name, "fixed"));
            }
            out.fixed[j] = Some(*v);
            out.start[j] = *v;
        }
        let mut seen_b = vec![false; names.len()];
        for (name, b) in &self.bounds {
            let j = index(name)?;
            if std::mem::replace(&mut seen_b[j], true) {
                return Err(dup(name, "bound"));
            }
            if seen_fix[j] {
                return Err(dup(name, "both fixed and bounded"));
            }
            out.bounds[j] = *b;
            if !seen[j] {
                // The model's guess may lie outside a user bound.
                out.start[j] = clamp_inside(out.start[j], *b);
            }
        }
        Ok(out)
    }
}

fn dup(name: &str, what: &'static str) -> ModelError {
    ModelError::DuplicateParameter {
        name: name.to_string(),
        what,
    }
}

/// A start inside `b`: the value clamped, or the midpoint of a finite
/// bound when the clamp would land on an end.
fn clamp_inside(v: f64, b: Bound) -> f64 {
    if b.contains(v) && v != b.lower && v != b.upper {
        return v;
    }
    if b.lower.is_finite() && b.upper.is_finite() {
        0.5 * (b.lower + b.upper)
    } else {
        b.clamp(v)
    }
}

/// Parses `name=value[,name=value...]`.
///
/// # Errors
/// [`ModelError::InvalidSpec`] naming the piece that does not parse.
///
/// ```
/// use rheo_models::params::parse_assignments;
/// let a = parse_assignments("k=1e-3, n=0.5").unwrap();
/// assert_eq!(a, vec![("k".to_string(), 1e-3), ("n".to_string(), 0.5)]);
/// assert!(parse_assignments("k").is_err());
/// ```
pub fn parse_assignments(text: &str) -> Result<Vec<(String, f64)>> {
    split_pairs(text, "NAME=VALUE with a number, e.g. k=1e-3,n=0.5")?
        .into_iter()
        .map(|(name, v)| {
            let x = parse_number(v).ok_or_else(|| ModelError::InvalidSpec {
                text: format!("{name}={v}"),
                expected: "NAME=VALUE with a finite number, e.g. n=0.5",
            })?;
            Ok((name, x))
        })
        .collect()
}

/// Parses `name=lower:upper[,...]`; an empty end is unbounded (`n=0.1:`).
///
/// # Errors
/// [`ModelError::InvalidSpec`] (not `NAME=LO:HI`, an end that is not a
/// number, `lower > upper`).
///
/// ```
/// use rheo_models::params::parse_bounds;
/// let b = parse_bounds("n=0.1:2,k=0:").unwrap();
/// assert_eq!(b[0].1.lower, 0.1);
/// assert_eq!(b[1].1.upper, f64::INFINITY);
/// assert!(parse_bounds("n=2:1").is_err());
/// ```
pub fn parse_bounds(text: &str) -> Result<Vec<(String, Bound)>> {
    const EXPECTED: &str = "NAME=LOWER:UPPER with numbers and LOWER <= UPPER, e.g. n=0.1:2 (an empty end is unbounded)";
    split_pairs(text, EXPECTED)?
        .into_iter()
        .map(|(name, v)| {
            let bad = || ModelError::InvalidSpec {
                text: format!("{name}={v}"),
                expected: EXPECTED,
            };
            let (lo, hi) = v.split_once(':').ok_or_else(bad)?;
            let end = |s: &str, inf: f64| -> Option<f64> {
                let s = s.trim();
                if s.is_empty() {
                    Some(inf)
                } else {
                    s.parse::<f64>().ok().filter(|x| !x.is_nan())
                }
            };
            let lower = end(lo, f64::NEG_INFINITY).ok_or_else(bad)?;
            let upper = end(hi, f64::INFINITY).ok_or_else(bad)?;
            if lower > upper {
                return Err(bad());
            }
            Ok((name, Bound::new(lower, upper)))
        })
        .collect()
}

fn parse_number(s: &str) -> Option<f64> {
    s.trim().parse::<f64>().ok().filter(|x| x.is_finite())
}

fn split_pairs<'a>(text: &'a str, expected: &'static str) -> Result<Vec<(String, &'a str)>> {
    let pairs: Vec<&str> = text.split(',').map(str::trim).collect();
    pairs
        .into_iter()
        .map(|t| match t.split_once('=') {
            Some((k, v)) if !k.trim().is_empty() => Ok((k.trim().to_string(), v.trim())),
            _ => Err(ModelError::InvalidSpec {
                text: t.to_string(),
                expected,
            }),
        })
        .collect()
}
