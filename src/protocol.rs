//! The stages of a run, in steps: when each begins and ends, and what
//! drives it.

use crate::config::{Drive, RunConfig, steps_for};

/// One stage of a run's schedule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Index in `stages` (0 for a run without stages).
    pub index: usize,
    /// The drive.
    pub drive: Drive,
    /// First step (exclusive: the stage runs steps `start + 1 ..= end`).
    pub start: u64,
    /// Last step.
    pub end: u64,
}

impl Segment {
    /// True when step `step` (numbered from 1) belongs to this stage.
    pub fn holds(&self, step: u64) -> bool {
        self.start < step && step <= self.end
    }

    /// The first step of the steady-state window of a staged run: the
    /// stage's second half.
    pub fn half(&self) -> u64 {
        self.start + (self.end - self.start) / 2
    }
}

impl RunConfig {
    /// The stages in steps: a run without `stages` is one stage at
    /// `shear_rate` for [`RunConfig::total_steps`]; a stage of strain `g` at
    /// rate `r` lasts `round(g / (r dt))` steps, one of time `t`
    /// `round(t / dt)`, at least one.
    pub fn schedule(&self) -> Vec<Segment> {
        let dt = self.integrator.dt;
        if self.stages.is_empty() {
            return vec![Segment {
                index: 0,
                drive: Drive::Rate(self.shear_rate),
                start: 0,
                end: self.total_steps(),
            }];
        }
        let mut start = 0;
        self.stages
            .iter()
            .enumerate()
            .map(|(index, stage)| {
                let steps = match (stage.strain, stage.time, stage.drive) {
                    (Some(g), _, Drive::Rate(r)) => steps_for(g, r, dt),
                    (_, Some(t), _) => ((t / dt).round() as u64).max(1),
                    _ => 1,
                };
                let s = Segment {
                    index,
                    drive: stage.drive,
                    start,
                    end: start + steps,
                };
                start += steps;
                s
            })
            .collect()
    }

    /// Steps of the whole schedule.
    pub fn schedule_steps(&self) -> u64 {
        self.schedule().last().map_or(0, |s| s.end)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{BoundarySpec, Stage};

    #[test]
    fn stages_follow_each_other_in_steps() {
        let mut c = RunConfig {
            boundary: BoundarySpec::Walls {
                thickness: 2.0,
                mass: None,
            },
            ..RunConfig::default()
        };
        c.integrator.dt = 0.2;
        c.stages = vec![
            Stage {
                drive: Drive::Rate(1e-3),
                strain: Some(1.0),
                time: None,
            },
            Stage {
                drive: Drive::Stress(1e-4),
                strain: None,
                time: Some(100.0),
            },
        ];
        let s = c.schedule();
        assert_eq!((s[0].start, s[0].end), (0, 5000));
        assert_eq!((s[1].start, s[1].end), (5000, 5500));
        assert!(s[1].holds(5001) && !s[1].holds(5000) && s[0].holds(5000));
        assert_eq!(s[1].half(), 5250);
        assert_eq!(c.schedule_steps(), 5500);
    }
}
