//! Athermal quasi-static shear: affine strain steps under Lees-Edwards, each
//! followed by energy minimisation, with the plastic events in between.

use crate::{
    ForceEval, Landscape, MinimiseInfo, MinimiseParams, QuasistaticError, minimise::minimise,
};
use rheodisk_boundary::{Boundary, LeesEdwards, Vec2};
use rheodisk_integrate::Particles;
use rheodisk_observe::{Estimate, block_average};
use rheodisk_potential::PairPotential;
use serde::{Deserialize, Serialize};

/// Applies the affine simple shear `x += dgamma y` to every disk and advances
/// the Lees-Edwards strain by `dgamma` (the image offset by `dgamma L_y`),
/// wrapping the disks into the box. Every pair separation, images included,
/// changes by exactly `dgamma dy_ij x_hat`.
pub fn affine_shear(
    particles: &mut Particles,
    boundary: &mut LeesEdwards,
    dgamma: f64,
) -> Result<(), QuasistaticError> {
    let next = LeesEdwards::at_strain(
        boundary.lx(),
        boundary.ly(),
        0.0,
        boundary.strain() + dgamma,
    )
    .map_err(|_| QuasistaticError::OutOfRange {
        field: "dgamma",
        value: dgamma,
        allowed: "finite",
    })?;
    for r in &mut particles.pos {
        r.x += dgamma * r.y;
        next.wrap(r);
    }
    *boundary = next;
    Ok(())
}

/// Settings of an AQS run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AqsParams {
    /// Strain of one affine step, `0 < dgamma <= 0.01`.
    pub dgamma: f64,
    /// Total strain, `> 0` (the number of steps is `round(strain / dgamma)`).
    pub strain: f64,
    /// Strain discarded before the steady-state averages, `0 <= transient < strain`.
    pub transient: f64,
    /// Blocks of the block-average error of the yield stress, `>= 2`.
    pub blocks: usize,
    /// The minimisation after each step.
    pub minimise: MinimiseParams,
    /// A step is a plastic event (a rearrangement) when some disk's
    /// non-affine displacement in it exceeds this (units `d_s`), `> 0`.
    /// Between events a step moves disks by about `dgamma` times an O(1-10)
    /// factor, so the default 0.01 suits `dgamma <= 1e-3`.
    pub move_threshold: f64,
}

impl Default for AqsParams {
    fn default() -> Self {
        Self {
            dgamma: 2e-4,
            strain: 0.2,
            transient: 0.05,
            blocks: 8,
            minimise: MinimiseParams::default(),
            move_threshold: 0.01,
        }
    }
}

impl AqsParams {
    /// Checks every field; the error names the field, the value and what is allowed.
    pub fn validate(&self) -> Result<(), QuasistaticError> {
        let bad = |field, value, allowed| {
            Err(QuasistaticError::OutOfRange {
                field,
                value,
                allowed,
            })
        };
        if !(self.dgamma > 0.0 && self.dgamma <= 0.01) {
            return bad("aqs.dgamma", self.dgamma, "0 < dgamma <= 0.01");
        }
        if !(self.strain.is_finite() && self.strain > 0.0) {
            return bad("aqs.strain", self.strain, "finite and > 0");
        }
        if !(self.transient >= 0.0 && self.transient < self.strain) {
            return bad("aqs.transient", self.transient, "0 <= transient < strain");
        }
        if self.blocks < 2 {
            return bad("aqs.blocks", self.blocks as f64, ">= 2");
        }
        if !(self.move_threshold.is_finite() && self.move_threshold > 0.0) {
            return bad("aqs.move_threshold", self.move_threshold, "finite and > 0");
        }
        self.minimise.validate()
    }

    /// Number of affine steps.
    pub fn steps(&self) -> u64 {
        (self.strain / self.dgamma).round().max(1.0) as u64
    }
}

/// One minimised state of the AQS curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AqsPoint {
    /// Strain.
    pub strain: f64,
    /// Shear stress `sigma = -W_xy / A` (units `eps / d_s^2`).
    pub sigma: f64,
    /// Pressure.
    pub pressure: f64,
    /// Potential energy per disk.
    pub energy: f64,
    /// Coordination number (pairs within range), as `rheodisk_observe`.
    pub z: f64,
    /// Largest force left by the minimiser.
    pub max_force: f64,
    /// Minimiser iterations of this step.
    pub iterations: u64,
}

/// A plastic event: a step whose minimisation moved some disk non-affinely
/// further than the threshold. Almost always the stress falls; in small
/// systems a rearrangement can also raise it (`stress_drop < 0`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlasticEvent {
    /// Index of the step (the state after it is point `step` of the curve,
    /// point 0 being the initial minimum).
    pub step: u64,
    /// Strain after the step.
    pub strain: f64,
    /// Stress before minus stress after (positive: a drop).
    pub stress_drop: f64,
    /// Energy per disk before minus after.
    pub energy_drop: f64,
    /// Disks whose non-affine displacement exceeded the threshold.
    pub moved: usize,
    /// Largest non-affine displacement.
    pub max_displacement: f64,
}

/// The result of an AQS run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AqsOutcome {
    /// The curve, starting with the minimised initial state.
    pub points: Vec<AqsPoint>,
    /// The plastic events, in order.
    pub events: Vec<PlasticEvent>,
    /// Steady-state AQS yield stress: the mean stress over strains
    /// `>= transient`, with its block-average error (`None` when the window
    /// holds fewer than two points a block).
    pub yield_stress: Option<Estimate>,
    /// Mean `z` over the same window.
    pub z: Option<Estimate>,
    /// Mean pressure over the same window.
    pub pressure: Option<Estimate>,
    /// Total minimiser iterations.
    pub iterations: u64,
}

/// Minimises, then shears `particles` quasi-statically in `boundary` (whose
/// strain advances; the shear rate is irrelevant) with `params`, calling
/// `on_point` after each minimised state with the point, the event the step
/// ended in (if it did) and the state.
pub fn run<P: PairPotential>(
    particles: &mut Particles,
    boundary: &mut LeesEdwards,
    potential: &P,
    params: &AqsParams,
    mut on_point: impl FnMut(&AqsPoint, Option<&PlasticEvent>, &Particles, &LeesEdwards),
) -> Result<AqsOutcome, QuasistaticError> {
    params.validate()?;
    let n = particles.len();
    let area = boundary.area();
    let mut landscape = Landscape::new(*potential, particles.max_diameter())?;
    let point = |b: &LeesEdwards, info: &MinimiseInfo| {
        let e: &ForceEval = &info.eval;
        AqsPoint {
            strain: b.strain(),
            sigma: e.sigma(area),
            pressure: e.pressure(area),
            energy: e.energy / n as f64,
            z: e.z(n),
            max_force: e.max_force,
            iterations: info.iterations,
        }
    };
    let info = minimise(&mut landscape, particles, &*boundary, &params.minimise)?;
    let mut points = vec![point(boundary, &info)];
    on_point(&points[0], None, particles, boundary);
    let mut events = Vec::new();
    let mut iterations = info.iterations;
    let mut before = particles.pos.clone();
    for step in 1..=params.steps() {
        before.copy_from_slice(&particles.pos);
        let strain_before = boundary.strain();
        affine_shear(particles, boundary, params.dgamma)?;
        let info = minimise(&mut landscape, particles, &*boundary, &params.minimise)?;
        iterations += info.iterations;
        let p = point(boundary, &info);
        let prev = *points.last().expect("the initial point");
        // Non-affine displacement: the move minus the affine part
        // dgamma y_before x_hat, by the minimum image of the new box.
        let dg = boundary.strain() - strain_before;
        let (mut moved, mut max_d) = (0usize, 0.0f64);
        for (r, r0) in particles.pos.iter().zip(&before) {
            let affine = Vec2::new(r0.x + dg * r0.y, r0.y);
            let d = boundary.min_image(r - affine).norm();
            max_d = max_d.max(d);
            moved += usize::from(d > params.move_threshold);
        }
        let drop = prev.sigma - p.sigma;
        let event = (moved > 0).then_some(PlasticEvent {
            step,
            strain: p.strain,
            stress_drop: drop,
            energy_drop: prev.energy - p.energy,
            moved,
            max_displacement: max_d,
        });
        on_point(&p, event.as_ref(), particles, boundary);
        events.extend(event);
        points.push(p);
    }
    let window: Vec<&AqsPoint> = points
        .iter()
        .filter(|p| p.strain - points[0].strain >= params.transient)
        .collect();
    let series = |f: fn(&AqsPoint) -> f64| {
        let v: Vec<f64> = window.iter().map(|p| f(p)).collect();
        block_average(&v, params.blocks)
    };
    Ok(AqsOutcome {
        yield_stress: series(|p| p.sigma),
        z: series(|p| p.z),
        pressure: series(|p| p.pressure),
        points,
        events,
        iterations,
    })
}

/// Closes in on the onset of a plastic event by bisection of the strain.
///
/// `particles` in `boundary` must be the minimised state before a step of
/// `params.dgamma` that ended in an event. Each of `halvings` rounds tries
/// half the remaining bracket: a step that moves no disk non-affinely by
/// more than `params.move_threshold` is taken, one that does is not. Returns
/// the last state before the event, within the returned strain width of the
/// instability, where the lowest eigenvalue of the Hessian has all but
/// vanished (a saddle-node: `lambda ~ (gamma_c - gamma)^(1/2)`).
pub fn approach_event<P: PairPotential>(
    particles: &Particles,
    boundary: &LeesEdwards,
    potential: &P,
    params: &AqsParams,
    halvings: u32,
) -> Result<(Particles, LeesEdwards, f64), QuasistaticError> {
    params.validate()?;
    let mut landscape = Landscape::new(*potential, particles.max_diameter())?;
    let (mut state, mut b) = (particles.clone(), *boundary);
    let mut h = params.dgamma;
    for _ in 0..halvings {
        h *= 0.5;
        let (mut trial, mut tb) = (state.clone(), b);
        affine_shear(&mut trial, &mut tb, h)?;
        landscape.invalidate();
        minimise(&mut landscape, &mut trial, &tb, &params.minimise)?;
        let moved = trial.pos.iter().zip(&state.pos).any(|(r, r0)| {
            let affine = Vec2::new(r0.x + h * r0.y, r0.y);
            tb.min_image(r - affine).norm() > params.move_threshold
        });
        if !moved {
            state = trial;
            b = tb;
        }
    }
    Ok((state, b, h))
}
