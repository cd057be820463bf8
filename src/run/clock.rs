//! The steps that organise a run.

use super::BATCH_ATOM_STEPS;
use crate::config::RunConfig;
use crate::protocol::Segment;

/// The steps that organise a run, derived once from its configuration.
#[derive(Debug, Clone, Copy)]
pub(super) struct Clock {
    /// Steps of the whole schedule.
    pub(super) total: u64,
    /// Steps between samples.
    pub(super) per_sample: u64,
    /// Steps between time-resolved profile frames.
    pub(super) frame_steps: u64,
    /// Steps between checkpoints.
    pub(super) checkpoint_steps: u64,
    /// Steps of one batch (whole samples, about [`BATCH_ATOM_STEPS`]).
    pub(super) batch_steps: u64,
    /// First step of the steady-state window.
    pub(super) window_start: u64,
    /// Strain of the whole schedule at the run's rate.
    pub(super) total_strain: f64,
}

impl Clock {
    pub(super) fn of(config: &RunConfig, schedule: &[Segment], n: usize) -> Self {
        let total = config.schedule_steps();
        let per_sample = config.steps_per_sample();
        let samples_per_checkpoint =
            ((config.run.checkpoint_every / config.run.sample_every).round() as u64).max(1);
        let frame_samples = config
            .run
            .profile_every
            .unwrap_or(0.25 * config.run.checkpoint_every)
            .max(config.run.sample_every)
            / config.run.sample_every;
        let dt = config.integrator.dt;
        // The first step of the steady-state window: after the transient, or
        // the last stage's second half.
        let window_start = if config.stages.is_empty() {
            (config.run.transient / (config.shear_rate * dt)).round() as u64
        } else {
            schedule.last().map_or(0, |s| s.half())
        };
        Clock {
            total,
            per_sample,
            frame_steps: per_sample * (frame_samples.round() as u64).max(1),
            checkpoint_steps: per_sample * samples_per_checkpoint,
            batch_steps: per_sample
                * (BATCH_ATOM_STEPS / (per_sample as f64 * n as f64))
                    .floor()
                    .max(1.0) as u64,
            window_start,
            total_strain: total as f64 * config.shear_rate * dt,
        }
    }
}
