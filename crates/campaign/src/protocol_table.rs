//! The protocol table, `protocols.csv` in a campaign folder: the rows,
//! columns and CSV are `rheodisk_table::protocol_table`, re-exported here;
//! [`rows`], the rows of a finished protocol point from its run's summary
//! (with a stress sweep's yield stresses, [`sweep_yield`]), are the
//! campaign's.

pub use rheodisk_table::protocol_table::*;

use crate::plan::PlannedPoint;
use crate::protocol::{Direction, ProtocolPoint};
use rheo_models::oscillatory::{SweepStep, yield_stresses};
use rheodisk::run::Summary;

/// The rows of a finished protocol point: one, or one a stage for a
/// stress sweep (without the columns over several points:
/// [`fill_groups`] sets those). Empty for a steady-shear point.
pub fn rows(point: &PlannedPoint, s: &Summary) -> Vec<ProtocolRow> {
    let Some(base) = row(point, s) else {
        return Vec::new();
    };
    let Some(ProtocolPoint::StressSweep {
        direction,
        flow_threshold,
        ..
    }) = &point.protocol
    else {
        return vec![base];
    };
    let steps: Vec<SweepStep> = s
        .stages
        .iter()
        .filter_map(|st| {
            Some(SweepStep {
                sigma0: st.sigma0?,
                rate: st.creep?.rate,
            })
        })
        .collect();
    let (yield_stress, arrest_stress) = sweep_yield(*direction, &steps, *flow_threshold);
    s.stages
        .iter()
        .map(|st| {
            let mut r = base.clone();
            r.direction = Some(direction.name().to_owned());
            r.stage = Some(st.index);
            r.sigma0 = st.sigma0;
            r.sigma = st.sigma;
            if let Some(c) = st.creep {
                r.creep_strain = Some(c.strain);
                r.compliance = c.compliance;
                r.creep_rate = Some(c.rate);
                r.final_rate = Some(c.final_rate);
                r.flows = Some(c.rate.abs() > *flow_threshold);
            }
            r.yield_stress = yield_stress;
            r.arrest_stress = arrest_stress;
            r
        })
        .collect()
}

/// The row of a finished protocol point (a stress sweep's without its
/// stages: [`rows`] has those; without the columns over
/// several points: [`fill_groups`] sets those). `None` for a
/// steady-shear point.
pub fn row(point: &PlannedPoint, s: &Summary) -> Option<ProtocolRow> {
    let proto = point.protocol.as_ref()?;
    let stage = s.stages.first();
    let mut row = ProtocolRow {
        phi: point.point.phi,
        u: point.point.u,
        n: point.point.n,
        seed: point.point.seed,
        protocol: proto.name().to_owned(),
        amplitude: None,
        omega: None,
        cycles: None,
        sigma0: None,
        gammadot: None,
        storage: None,
        storage_err: None,
        loss: None,
        loss_err: None,
        i3_i1: None,
        i3_i1_err: None,
        work_over_dissipated: None,
        yield_strain: None,
        creep_strain: None,
        compliance: None,
        creep_rate: None,
        final_rate: None,
        peak_stress: None,
        strain_at_peak: None,
        steady_stress: None,
        seeds: None,
        peak_stress_mean: None,
        peak_stress_err: None,
        strain_at_peak_mean: None,
        strain_at_peak_err: None,
        recovery: None,
        recovered_strain: None,
        recoverable_fraction: None,
        direction: None,
        stage: None,
        flows: None,
        yield_stress: None,
        arrest_stress: None,
        sigma: stage.map_or(s.sigma.mean, |st| st.sigma),
        z: s.z.mean,
        wall_seconds: s.wall_seconds,
        steps: s.steps,
        id: point.id.clone(),
    };
    match *proto {
        ProtocolPoint::Oscillation {
            amplitude,
            omega,
            cycles,
            ..
        } => {
            row.amplitude = Some(amplitude);
            row.omega = Some(omega);
            row.cycles = Some(cycles);
            if let Some(o) = stage.and_then(|st| st.oscillation) {
                row.storage = Some(o.storage.mean);
                row.storage_err = Some(o.storage.err);
                row.loss = Some(o.loss.mean);
                row.loss_err = Some(o.loss.err);
                row.i3_i1 = Some(o.i3_i1.mean);
                row.i3_i1_err = Some(o.i3_i1.err);
                row.work_over_dissipated = Some(o.work.mean / o.dissipated.mean);
            }
        }
        ProtocolPoint::Creep {
            sigma0, recovery, ..
        } => {
            row.sigma0 = Some(sigma0);
            if let Some(c) = stage.and_then(|st| st.creep) {
                row.creep_strain = Some(c.strain);
                row.compliance = c.compliance;
                row.creep_rate = Some(c.rate);
                row.final_rate = Some(c.final_rate);
            }
            row.recovery = recovery;
            if let (Some(_), Some(creep), Some(rec)) = (recovery, stage, s.stages.get(1)) {
                let recovered = creep.end_strain - rec.end_strain;
                row.recovered_strain = Some(recovered);
                row.recoverable_fraction = row
                    .creep_strain
                    .filter(|&g| g != 0.0)
                    .map(|g| recovered / g);
            }
        }
        ProtocolPoint::StressSweep { .. } => {}
        ProtocolPoint::Startup { .. } => {
            row.gammadot = Some(point.point.gammadot);
            if let Some(o) = stage.and_then(|st| st.startup) {
                row.peak_stress = Some(o.peak_stress);
                row.strain_at_peak = Some(o.strain_at_peak);
                row.steady_stress = Some(o.steady_stress);
            }
        }
    }
    Some(row)
}

/// A stress sweep's yield stress and the neighbouring stress that arrests:
/// up, the static yield stress (the lowest stress from which on every stage
/// flows) and the stage below it; down, the dynamic one (the lowest stress
/// that flows before the first arrest) and that arrest
/// (`rheo_models::oscillatory::yield_stresses`; a stage flows when its mean
/// rate over its second half exceeds `threshold`). `steps` are in the order
/// they ran.
pub fn sweep_yield(
    direction: Direction,
    steps: &[SweepStep],
    threshold: f64,
) -> (Option<f64>, Option<f64>) {
    match direction {
        Direction::Up => {
            let (yield_stress, _) = yield_stresses(steps, &[], threshold);
            let arrest = yield_stress.and_then(|y| {
                let k = steps.iter().position(|s| s.sigma0 == y)?;
                k.checked_sub(1).map(|j| steps[j].sigma0)
            });
            (yield_stress, arrest)
        }
        Direction::Down => {
            let (_, yield_stress) = yield_stresses(&[], steps, threshold);
            let arrest = yield_stress.and_then(|y| {
                let k = steps.iter().position(|s| s.sigma0 == y)?;
                steps.get(k + 1).map(|s| s.sigma0)
            });
            (yield_stress, arrest)
        }
    }
}
