//! The protocol table, `protocols.csv` in a campaign folder: one row a
//! finished protocol point (the steady-shear points are in `table.csv`).
//!
//! Columns: `phi, u, N, seed` (the state point); `protocol` (`oscillation`,
//! `creep` or `startup`); the drive, `amplitude, omega, cycles` (an
//! oscillation), `sigma0` (a creep), `gammadot` (a start-up's rate; empty
//! for the others); an oscillation's moduli over its cycles after the
//! first, `storage, storage_err, loss, loss_err, i3_i1, i3_i1_err` (`G'`,
//! `G''`, `I3/I1`, errors the spread over cycles over `sqrt(cycles)`) and
//! `work_over_dissipated` (the loop's work over the damping's dissipation,
//! about 1); `yield_strain`, the `G' = G''` crossing of the amplitude sweep
//! of the row's `(phi, u, N, seed, omega, cycles)` (empty without a
//! crossing); a creep's `creep_strain, compliance, creep_rate, final_rate`
//! (strain gained, `J = strain / sigma0` at the end, the mean rate over the
//! second half and over the last tenth: about 0 for an arrest); a
//! start-up's `peak_stress, strain_at_peak, steady_stress` and, over the
//! seeds of its `(phi, u, N, gammadot)`, `seeds, peak_stress_mean,
//! peak_stress_err, strain_at_peak_mean, strain_at_peak_err` (standard
//! errors of the mean over seeds; 0 for one seed); a creep's `recovery`
//! (its length), `recovered_strain` (strain at the end of the creep minus
//! strain at the end of the recovery) and `recoverable_fraction`
//! (`recovered_strain / creep_strain`); a stress sweep's (`stress_sweep`,
//! one row a stage, all with the run's id) `direction` (`up`, `down`),
//! `stage`, `sigma0` and the creep columns of the stage, `flows` (its
//! mean rate over its second half above the sweep's `flow_threshold`),
//! `yield_stress` (up: the static yield stress, the lowest stress from
//! which on every stage flows; down: the dynamic one, the lowest stress
//! that flows before the first arrest; `rheo_models::oscillatory::
//! yield_stresses`) and `arrest_stress` (the neighbouring stress that
//! arrests: the yield stress lies in `(arrest_stress, yield_stress]`);
//! then `sigma, z` (means over the stage's second half; a sweep's `z` is
//! its last stage's), `wall_seconds, steps, id`.
//!
//! The rows of a finished run, with the stress sweep's yield stresses, are
//! `rheodisk_campaign::protocol_table::rows`; [`fill_groups`] then sets the
//! columns over several rows.

use crate::error::TableError;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// File name of the protocol table in a campaign folder.
pub const PROTOCOL_TABLE_FILE: &str = "protocols.csv";

/// One row of the protocol table.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ProtocolRow {
    /// Packing fraction.
    pub phi: f64,
    /// Attraction parameter.
    pub u: f64,
    /// Number of disks.
    #[serde(rename = "N")]
    pub n: usize,
    /// Seed.
    pub seed: u64,
    /// `oscillation`, `creep` or `startup`.
    pub protocol: String,
    /// Strain amplitude `gamma_0` (oscillation).
    pub amplitude: Option<f64>,
    /// Angular frequency `omega` (oscillation).
    pub omega: Option<f64>,
    /// Whole cycles run (oscillation).
    pub cycles: Option<u32>,
    /// Imposed stress (creep).
    pub sigma0: Option<f64>,
    /// Imposed rate (start-up).
    pub gammadot: Option<f64>,
    /// Storage modulus `G'`, mean over the cycles after the first.
    pub storage: Option<f64>,
    /// Its standard error over cycles.
    pub storage_err: Option<f64>,
    /// Loss modulus `G''`.
    pub loss: Option<f64>,
    /// Its standard error over cycles.
    pub loss_err: Option<f64>,
    /// Third to first harmonic, `I3/I1`.
    pub i3_i1: Option<f64>,
    /// Its standard error over cycles.
    pub i3_i1_err: Option<f64>,
    /// Work per cycle over the energy the damping dissipated per cycle.
    pub work_over_dissipated: Option<f64>,
    /// Yield strain (`G' = G''`) of the row's amplitude sweep.
    pub yield_strain: Option<f64>,
    /// Strain gained over the creep.
    pub creep_strain: Option<f64>,
    /// Creep compliance at the end, `J = strain / sigma0`.
    pub compliance: Option<f64>,
    /// Mean rate over the creep's second half.
    pub creep_rate: Option<f64>,
    /// Mean rate over the creep's last tenth (about 0: an arrest).
    pub final_rate: Option<f64>,
    /// Largest stress of the start-up (running mean over 5 samples).
    pub peak_stress: Option<f64>,
    /// Strain at the peak.
    pub strain_at_peak: Option<f64>,
    /// Mean stress over the start-up's second half.
    pub steady_stress: Option<f64>,
    /// Seeds of the row's `(phi, u, N, gammadot)` start-ups in the table.
    pub seeds: Option<usize>,
    /// Peak stress averaged over those seeds.
    pub peak_stress_mean: Option<f64>,
    /// Its standard error over seeds.
    pub peak_stress_err: Option<f64>,
    /// Strain at the peak averaged over the seeds.
    pub strain_at_peak_mean: Option<f64>,
    /// Its standard error over seeds.
    pub strain_at_peak_err: Option<f64>,
    /// Length of the recovery at `sigma_0 = 0` after a creep.
    pub recovery: Option<f64>,
    /// Strain at the end of the creep minus strain at the end of the
    /// recovery.
    pub recovered_strain: Option<f64>,
    /// `recovered_strain / creep_strain`.
    pub recoverable_fraction: Option<f64>,
    /// Direction of a stress sweep, `up` or `down`.
    pub direction: Option<String>,
    /// Index of the stress sweep's stage in its run.
    pub stage: Option<usize>,
    /// Whether the stage flows (mean rate over its second half above the
    /// sweep's threshold).
    pub flows: Option<bool>,
    /// The sweep's yield stress: static (up) or dynamic (down).
    pub yield_stress: Option<f64>,
    /// The stress next to it that arrests (the bracket's lower end).
    pub arrest_stress: Option<f64>,
    /// Mean shear stress over the stage's second half.
    pub sigma: f64,
    /// Mean coordination number over the stage's second half.
    pub z: f64,
    /// Wall time of the point's run, seconds.
    pub wall_seconds: f64,
    /// Steps run.
    pub steps: u64,
    /// Id of the point (its directory under `workspace/`).
    pub id: String,
}

/// Column names, in order.
pub const PROTOCOL_COLUMNS: [&str; 43] = [
    "phi",
    "u",
    "N",
    "seed",
    "protocol",
    "amplitude",
    "omega",
    "cycles",
    "sigma0",
    "gammadot",
    "storage",
    "storage_err",
    "loss",
    "loss_err",
    "i3_i1",
    "i3_i1_err",
    "work_over_dissipated",
    "yield_strain",
    "creep_strain",
    "compliance",
    "creep_rate",
    "final_rate",
    "peak_stress",
    "strain_at_peak",
    "steady_stress",
    "seeds",
    "peak_stress_mean",
    "peak_stress_err",
    "strain_at_peak_mean",
    "strain_at_peak_err",
    "recovery",
    "recovered_strain",
    "recoverable_fraction",
    "direction",
    "stage",
    "flows",
    "yield_stress",
    "arrest_stress",
    "sigma",
    "z",
    "wall_seconds",
    "steps",
    "id",
];

impl ProtocolRow {
    /// Whether `other` is at the same `(phi, u, N, seed)` (same bits).
    pub fn same_state(&self, other: &ProtocolRow) -> bool {
        self.phi.to_bits() == other.phi.to_bits()
            && self.u.to_bits() == other.u.to_bits()
            && (self.n, self.seed) == (other.n, other.seed)
    }
}

/// Mean and standard error of the mean (0 for one value).
fn mean_err(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (mean, 0.0);
    }
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// Sets the columns over several rows: the yield strain of each amplitude
/// sweep (oscillation rows of one `(phi, u, N, seed, omega, cycles)`, by
/// `rheo_models::oscillatory::yield_strain`) and the seed averages of each
/// start-up `(phi, u, N, gammadot)`.
pub fn fill_groups(rows: &mut [ProtocolRow]) {
    let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
    for k in 0..rows.len() {
        let r = &rows[k];
        match r.protocol.as_str() {
            "oscillation" => {
                let mut sweep: Vec<(f64, f64, f64)> = rows
                    .iter()
                    .filter(|q| {
                        q.protocol == "oscillation"
                            && same(q.phi, r.phi)
                            && same(q.u, r.u)
                            && q.n == r.n
                            && q.seed == r.seed
                            && q.omega == r.omega
                            && q.cycles == r.cycles
                    })
                    .filter_map(|q| Some((q.amplitude?, q.storage?, q.loss?)))
                    .collect();
                sweep.sort_by(|a, b| a.0.total_cmp(&b.0));
                sweep.dedup_by(|a, b| a.0 == b.0);
                let g0: Vec<f64> = sweep.iter().map(|s| s.0).collect();
                let gp: Vec<f64> = sweep.iter().map(|s| s.1).collect();
                let gpp: Vec<f64> = sweep.iter().map(|s| s.2).collect();
                rows[k].yield_strain = if g0.len() >= 2 {
                    rheo_models::oscillatory::yield_strain(&g0, &gp, &gpp)
                } else {
                    None
                };
            }
            "startup" => {
                let group: Vec<(f64, f64)> = rows
                    .iter()
                    .filter(|q| {
                        q.protocol == "startup"
                            && same(q.phi, r.phi)
                            && same(q.u, r.u)
                            && q.n == r.n
                            && q.gammadot == r.gammadot
                    })
                    .filter_map(|q| Some((q.peak_stress?, q.strain_at_peak?)))
                    .collect();
                if group.is_empty() {
                    continue;
                }
                let peaks: Vec<f64> = group.iter().map(|g| g.0).collect();
                let strains: Vec<f64> = group.iter().map(|g| g.1).collect();
                let (pm, pe) = mean_err(&peaks);
                let (sm, se) = mean_err(&strains);
                let r = &mut rows[k];
                r.seeds = Some(group.len());
                r.peak_stress_mean = Some(pm);
                r.peak_stress_err = Some(pe);
                r.strain_at_peak_mean = Some(sm);
                r.strain_at_peak_err = Some(se);
            }
            _ => {}
        }
    }
}

/// The protocol table as CSV text (header and rows in the given order).
pub fn to_csv(rows: &[ProtocolRow]) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    if rows.is_empty() {
        w.write_record(PROTOCOL_COLUMNS).expect("writes to memory");
    }
    for r in rows {
        w.serialize(r).expect("a row serialises");
    }
    String::from_utf8(w.into_inner().expect("writes to memory")).expect("CSV is UTF-8")
}

/// Writes the protocol table atomically.
pub fn write(path: &Path, rows: &[ProtocolRow]) -> Result<(), TableError> {
    let tmp = path.with_extension(format!("csv.{}.tmp", std::process::id()));
    std::fs::write(&tmp, to_csv(rows)).map_err(TableError::io(&tmp))?;
    std::fs::rename(&tmp, path).map_err(TableError::io(path))
}

/// Reads a protocol table.
pub fn read(path: &Path) -> Result<Vec<ProtocolRow>, TableError> {
    let text = std::fs::read_to_string(path).map_err(TableError::io(path))?;
    from_csv(&text).map_err(|message| TableError::Format {
        path: path.to_owned(),
        message,
    })
}

/// Parses a protocol table from CSV text.
pub fn from_csv(text: &str) -> Result<Vec<ProtocolRow>, String> {
    let mut r = csv::Reader::from_reader(text.as_bytes());
    r.deserialize()
        .enumerate()
        .map(|(i, row)| row.map_err(|e| format!("row {}: {e}", i + 1)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn osc(amplitude: f64, storage: f64, loss: f64) -> ProtocolRow {
        ProtocolRow {
            phi: 0.82,
            u: 2e-3,
            n: 64,
            seed: 1,
            protocol: "oscillation".into(),
            amplitude: Some(amplitude),
            omega: Some(0.01),
            cycles: Some(4),
            sigma0: None,
            gammadot: None,
            storage: Some(storage),
            storage_err: Some(0.0),
            loss: Some(loss),
            loss_err: Some(0.0),
            i3_i1: Some(0.0),
            i3_i1_err: Some(0.0),
            work_over_dissipated: Some(1.0),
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
            sigma: 0.0,
            z: 4.0,
            wall_seconds: 1.0,
            steps: 10,
            id: format!("osc{amplitude}"),
            ..ProtocolRow::default()
        }
    }

    #[test]
    fn the_yield_strain_of_synthetic_rows_is_the_log_interpolated_crossing() {
        // G' falls from 10 to 1 between gamma_0 = 1e-2 and 1e-1, G'' = 4
        // throughout: G' - G'' goes from 6 to -3, linear in log gamma_0,
        // so it crosses zero two thirds of the way, at 10^(-2 + 2/3).
        let mut rows = vec![
            osc(1e-3, 10.0, 4.0),
            osc(1e-2, 10.0, 4.0),
            osc(1e-1, 1.0, 4.0),
        ];
        fill_groups(&mut rows);
        let expected = 10f64.powf(-2.0 + 2.0 / 3.0);
        for r in &rows {
            let y = r.yield_strain.expect("a crossing");
            assert!((y - expected).abs() < 1e-12 * expected, "{y} vs {expected}");
        }
        // Read back from CSV: the same rows.
        assert_eq!(from_csv(&to_csv(&rows)).unwrap(), rows);
        // Another omega is another sweep: a single point, no yield strain.
        rows[0].omega = Some(0.1);
        fill_groups(&mut rows);
        assert_eq!(rows[0].yield_strain, None);
    }

    #[test]
    fn start_up_rows_get_their_seed_averages() {
        let mut rows: Vec<ProtocolRow> = [(1, 0.010, 0.1), (2, 0.012, 0.2), (3, 0.014, 0.3)]
            .iter()
            .map(|&(seed, peak, at)| {
                let mut r = osc(1.0, 0.0, 0.0);
                r.protocol = "startup".into();
                r.seed = seed;
                r.amplitude = None;
                r.gammadot = Some(1e-3);
                r.peak_stress = Some(peak);
                r.strain_at_peak = Some(at);
                r
            })
            .collect();
        fill_groups(&mut rows);
        for r in &rows {
            assert_eq!(r.seeds, Some(3));
            assert!((r.peak_stress_mean.unwrap() - 0.012).abs() < 1e-15);
            // sample sd 0.002, over sqrt(3)
            assert!((r.peak_stress_err.unwrap() - 0.002 / 3f64.sqrt()).abs() < 1e-15);
            assert!((r.strain_at_peak_mean.unwrap() - 0.2).abs() < 1e-15);
        }
    }
}
