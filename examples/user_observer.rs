//! An observer written in user code, attached to a run with a trigger: it
//! writes a file of its own into the run folder and resumes with the run.
//!
//! ```text
//! cargo run --release --example user_observer
//! ```
//!
//! `Fastest` records, every 0.05 of strain, the largest peculiar speed of
//! a disk and the mean squared peculiar speed (the non-affine agitation).
//! Its rows are its part of the run's checkpoints (`Observer::save`), so a
//! run stopped between checkpoints and resumed, with the observer attached
//! again under the same name, writes `fastest.csv` as if it had never
//! stopped; `finish` writes the file when the run ends.

use rheodisk::run::{self, Run};
use rheodisk::{Error, Observer, ObserverError, RunConfig, Snapshot, Trigger};
use std::path::{Path, PathBuf};

/// Largest and mean squared peculiar speed, one row per firing.
struct Fastest {
    path: PathBuf,
    rows: String,
}

impl Fastest {
    fn new(dir: &Path) -> Self {
        Fastest {
            path: dir.join("fastest.csv"),
            rows: String::new(),
        }
    }
}

impl Observer for Fastest {
    fn observe(&mut self, s: &Snapshot<'_>) {
        let p = s.particles;
        let (mut max, mut sum) = (0.0_f64, 0.0);
        for c in &p.vel {
            let c2 = c.norm_squared();
            max = max.max(c2);
            sum += c2;
        }
        let mean = sum / p.vel.len() as f64;
        self.rows
            .push_str(&format!("{:e},{:e},{:e}\n", s.strain, max.sqrt(), mean));
    }

    fn save(&self) -> Option<String> {
        Some(self.rows.clone())
    }

    fn restore(&mut self, saved: &str) -> Result<(), ObserverError> {
        self.rows = saved.to_owned();
        Ok(())
    }

    fn finish(&mut self) -> Result<(), ObserverError> {
        let text = format!("strain,max_speed,mean_speed2\n{}", self.rows);
        run::write_atomic(&self.path, text.as_bytes())?;
        Ok(())
    }
}

/// A short run of 300 disks with the observer attached; with `stop_after`,
/// stopped after that many batches and resumed. Returns `fastest.csv`.
pub fn observed_run(dir: &Path, stop_after: Option<usize>) -> Result<String, Error> {
    let config = RunConfig::from_ron(
        "(system: (n: 300), shear_rate: 1e-2, run: (strain: 1.0, transient: 0.2, \
         checkpoint_every: 0.25))",
    )?;
    let attach = |run: &mut Run| {
        run.attach(
            "fastest",
            Trigger::Strain(0.05),
            Box::new(Fastest::new(dir)),
        )
    };
    let mut r = Run::start(&config, Some(dir))?;
    attach(&mut r)?;
    let mut batches = 0;
    let mut stop = || {
        batches += 1;
        stop_after.is_some_and(|k| batches > k)
    };
    match r.run_to_end(&mut |_| {}, &mut stop) {
        Err(Error::Interrupted { .. }) => {
            // What a new process does after a kill: the folder, resumed.
            let mut r = Run::resume(dir)?;
            attach(&mut r)?;
            r.run_to_end(&mut |_| {}, &mut || false)?;
        }
        other => {
            other?;
        }
    }
    std::fs::read_to_string(dir.join("fastest.csv")).map_err(|source| Error::Io {
        path: dir.join("fastest.csv"),
        source,
    })
}

#[allow(dead_code)]
fn main() -> Result<(), Error> {
    let dir = Path::new("runs/user-observer");
    let text = observed_run(dir, Some(2))?;
    print!("{text}");
    println!("(written to {})", dir.join("fastest.csv").display());
    Ok(())
}
