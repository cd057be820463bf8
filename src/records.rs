//! The text a run folder's records are made of: `timeseries.csv`,
//! `temperature.csv` and the samples inside `checkpoint.json`.
//!
//! A run rewrites these files whole at every checkpoint (each stays a
//! complete, atomically replaced file that a kill cannot leave half
//! written). [`Records`] keeps their text and extends it by one row per
//! sample, so that each sample is formatted once in a run and a checkpoint
//! costs a copy of bytes, not a new formatting of every sample so far. The
//! text is byte for byte what [`timeseries_csv_with`], [`temperature_csv`]
//! and `serde_json` give for the same samples (tested below).

use crate::checkpoint::Checkpoint;
use rheodisk_observe::Sample;
use std::fmt::Write;

/// One row of [`timeseries_csv_with`] (with its newline) appended to `out`.
fn push_timeseries_row(
    out: &mut String,
    s: &Sample,
    walls: bool,
    ledger: bool,
    stage: Option<Option<u32>>,
) {
    let mut first = true;
    let mut field = |out: &mut String, v: f64| {
        if !first {
            out.push(',');
        }
        first = false;
        write!(out, "{v:e}").expect("writing to a String");
    };
    for v in s.values() {
        field(out, v);
    }
    if walls {
        for v in s.walls.values() {
            field(out, v);
        }
    }
    if ledger {
        for v in s.ledger.values() {
            field(out, v);
        }
    }
    if let Some(stage) = stage {
        out.push(',');
        if let Some(i) = stage {
            write!(out, "{i}").expect("writing to a String");
        }
    }
    out.push('\n');
}

/// The header line of [`timeseries_csv_with`] (with its newline).
fn timeseries_header(walls: bool, ledger: bool, staged: bool) -> String {
    use rheodisk_observe::{LedgerSample, WallSample};
    let mut header: Vec<&str> = Sample::COLUMNS.to_vec();
    if walls {
        header.extend(WallSample::COLUMNS);
    }
    if ledger {
        header.extend(LedgerSample::COLUMNS);
    }
    if staged {
        header.push("stage");
    }
    let mut out = header.join(",");
    out.push('\n');
    out
}

/// The time series as CSV text.
pub fn timeseries_csv(samples: &[Sample]) -> String {
    timeseries_csv_with(samples, false, false, &[])
}

/// The time series as CSV text: [`Sample::COLUMNS`], then with `walls` the
/// walls' columns ([`rheodisk_observe::WallSample::COLUMNS`]), with `ledger`
/// the energy ledger's ([`rheodisk_observe::LedgerSample::COLUMNS`]), then
/// with `stages` (one per sample) the column `stage`.
pub fn timeseries_csv_with(
    samples: &[Sample],
    walls: bool,
    ledger: bool,
    stages: &[u32],
) -> String {
    let staged = !stages.is_empty();
    let mut out = timeseries_header(walls, ledger, staged);
    for (k, s) in samples.iter().enumerate() {
        let stage = staged.then(|| stages.get(k).copied());
        push_timeseries_row(&mut out, s, walls, ledger, stage);
    }
    out
}

/// One row of [`temperature_csv`] appended to `out`.
fn push_temperature_row(out: &mut String, s: &Sample, [kin, conf]: [f64; 2]) {
    writeln!(out, "{:e},{:e},{kin:e},{conf:e}", s.strain, s.time).expect("writing to a String");
}

/// The temperatures of the samples as CSV text
/// ([`crate::run::TEMPERATURE_FILE`]).
pub fn temperature_csv(samples: &[Sample], temperatures: &[[f64; 2]]) -> String {
    let mut out = String::from("strain,time,t_kin,t_conf\n");
    for (s, t) in samples.iter().zip(temperatures) {
        push_temperature_row(&mut out, s, *t);
    }
    out
}

/// The growing text of a run's records, one sample at a time.
pub(crate) struct Records {
    walls: bool,
    ledger: bool,
    staged: bool,
    timeseries: String,
    temperatures: String,
    /// The samples as `checkpoint.json` holds them, comma-separated.
    samples_json: String,
}

/// Where a checkpoint's samples go in its JSON text: `Checkpoint`'s fields
/// in declaration order put `samples` between `state` and `wall_seconds`.
const EMPTY_SAMPLES: &str = ",\"samples\":[],\"wall_seconds\":";

impl Records {
    /// The records of `samples` (with their `stages` in a staged run, their
    /// `temperatures` with a thermostat): a resumed run's, or none.
    pub(crate) fn new(
        samples: &[Sample],
        stages: &[u32],
        temperatures: &[[f64; 2]],
        walls: bool,
        ledger: bool,
        staged: bool,
    ) -> Self {
        let mut r = Self {
            walls,
            ledger,
            staged,
            timeseries: timeseries_header(walls, ledger, staged),
            temperatures: String::from("strain,time,t_kin,t_conf\n"),
            samples_json: String::new(),
        };
        for (k, s) in samples.iter().enumerate() {
            r.push(s, stages.get(k).copied(), temperatures.get(k).copied());
        }
        r
    }

    /// Appends one sample (its stage, its temperatures).
    pub(crate) fn push(&mut self, s: &Sample, stage: Option<u32>, temperature: Option<[f64; 2]>) {
        let stage = self.staged.then_some(stage);
        push_timeseries_row(&mut self.timeseries, s, self.walls, self.ledger, stage);
        if let Some(t) = temperature {
            push_temperature_row(&mut self.temperatures, s, t);
        }
        if !self.samples_json.is_empty() {
            self.samples_json.push(',');
        }
        self.samples_json
            .push_str(&serde_json::to_string(s).expect("a sample serialises"));
    }

    /// `timeseries.csv`.
    pub(crate) fn timeseries(&self) -> &str {
        &self.timeseries
    }

    /// `temperature.csv`.
    pub(crate) fn temperatures(&self) -> &str {
        &self.temperatures
    }

    /// The JSON text of `cp`, whose `samples` must be empty, holding the
    /// samples pushed so far: byte for byte `serde_json::to_string` of `cp`
    /// with those samples.
    pub(crate) fn checkpoint_json(&self, cp: &Checkpoint) -> String {
        assert!(cp.samples.is_empty(), "the samples come from the records");
        let text = serde_json::to_string(cp).expect("a checkpoint serialises");
        let at = text
            .find(EMPTY_SAMPLES)
            .expect("a checkpoint's samples between its state and its wall time");
        let split = at + ",\"samples\":[".len();
        let mut out = String::with_capacity(text.len() + self.samples_json.len());
        out.push_str(&text[..split]);
        out.push_str(&self.samples_json);
        out.push_str(&text[split..]);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::RunConfig;
    use proptest::prelude::*;
    use rheodisk_observe::{LedgerSample, WallSample};

    /// Samples whose fields are all different, of any magnitude and sign.
    fn samples(values: &[f64]) -> Vec<Sample> {
        values
            .chunks(4)
            .map(|c| {
                let v = |k: usize| c[k % c.len()] / (1.0 + k as f64);
                Sample {
                    strain: v(0),
                    time: v(1),
                    sigma: v(2),
                    sigma_kinetic: v(3),
                    sigma_conservative: -v(4),
                    sigma_dissipative: v(5),
                    pressure: v(6),
                    pressure_kinetic: v(7),
                    pressure_conservative: v(8),
                    pressure_dissipative: -v(9),
                    z: v(10),
                    z_contact: v(11),
                    energy_potential: v(12),
                    energy_kinetic: v(13),
                    power_in: v(14),
                    dissipation: v(15),
                    walls: WallSample {
                        gammadot_w: v(16),
                        velocity: v(17),
                        displacement: v(18),
                        force_bottom: v(19),
                        force_top: -v(20),
                        sigma_wall: v(21),
                    },
                    ledger: LedgerSample {
                        work_in: v(22),
                        dissipated: v(23),
                        heat_in: v(24),
                    },
                }
            })
            .collect()
    }

    /// The time series formatted as a reader of the columns expects: every
    /// value in Rust's shortest exponent form, comma-separated.
    fn reference_csv(
        s: &[Sample],
        walls: bool,
        ledger: bool,
        staged: bool,
        stages: &[u32],
    ) -> String {
        let mut out = timeseries_header(walls, ledger, staged);
        for (k, x) in s.iter().enumerate() {
            let mut row: Vec<String> = x.values().iter().map(|v| format!("{v:e}")).collect();
            if walls {
                row.extend(x.walls.values().iter().map(|v| format!("{v:e}")));
            }
            if ledger {
                row.extend(x.ledger.values().iter().map(|v| format!("{v:e}")));
            }
            if staged {
                row.push(stages[k].to_string());
            }
            out += &row.join(",");
            out.push('\n');
        }
        out
    }

    fn checkpoint(
        samples: Vec<Sample>,
        stages: Vec<u32>,
        temperatures: Vec<[f64; 2]>,
    ) -> Checkpoint {
        Checkpoint {
            config: RunConfig::default(),
            state: serde_json::json!({"pos": [[0.5, 1.25]], "samples": [], "steps": 7}),
            samples,
            wall_seconds: 12.5,
            profile: None,
            strain_origin: 0.25,
            sample_stages: stages,
            profiles_bytes: 99,
            state_checksum: Some("0123".into()),
            counters_before: Default::default(),
            trajectory_frames: 3,
            temperatures,
            observers: [("user".to_owned(), "{\"seen\":[1,2]}".to_owned())].into(),
            profiles_fnv: Some("00ff".into()),
            trajectory_fnv: None,
            checksum: Some("0".repeat(16)),
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            failure_persistence: None,
            ..ProptestConfig::default()
        })]

        /// The records grown one sample at a time are the files written
        /// whole from all samples, byte for byte, and the checkpoint's text
        /// reads back to the same bits.
        #[test]
        fn records_grown_by_samples_are_the_whole_files(
            values in prop::collection::vec(
                prop_oneof![any::<f64>().prop_filter("finite", |v| v.is_finite()), -1e-300f64..1e300],
                0..40,
            ),
            walls in any::<bool>(),
            ledger in any::<bool>(),
            staged in any::<bool>(),
            thermal in any::<bool>(),
            resumed_at in 0usize..12,
        ) {
            let all = samples(&values);
            let stages: Vec<u32> = if staged { (0..all.len() as u32).map(|k| k / 3).collect() } else { vec![] };
            let temps: Vec<[f64; 2]> = if thermal { all.iter().map(|s| [s.sigma, s.z]).collect() } else { vec![] };
            // A resumed run starts its records from the checkpoint's samples.
            let cut = resumed_at.min(all.len());
            let mut r = Records::new(
                &all[..cut],
                &stages[..cut.min(stages.len())],
                &temps[..cut.min(temps.len())],
                walls,
                ledger,
                staged,
            );
            for k in cut..all.len() {
                r.push(&all[k], stages.get(k).copied(), temps.get(k).copied());
            }
            prop_assert_eq!(r.timeseries(), reference_csv(&all, walls, ledger, staged, &stages));
            // (A staged run's header names its stage column before its first sample.)
            if !(staged && all.is_empty()) {
                prop_assert_eq!(r.timeseries(), timeseries_csv_with(&all, walls, ledger, &stages));
            }
            if thermal {
                prop_assert_eq!(r.temperatures(), temperature_csv(&all, &temps));
            }
            let whole = checkpoint(all.clone(), stages.clone(), temps.clone());
            let text = r.checkpoint_json(&checkpoint(vec![], stages, temps));
            prop_assert_eq!(&text, &serde_json::to_string(&whole).unwrap());
            let back: Checkpoint = serde_json::from_str(&text).unwrap();
            prop_assert_eq!(back.samples.len(), all.len());
            for (a, b) in back.samples.iter().zip(&all) {
                prop_assert_eq!(a, b);
            }
        }
    }
}
