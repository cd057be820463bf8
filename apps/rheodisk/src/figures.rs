//! `rheodisk figures`: the study's figures from a campaign table (figures
//! 1-4), from a run folder with profiles (figure 5) or from
//! stress-controlled run folders (supplemental figure 1).
//!
//! ```text
//! rheodisk figures CAMPAIGN_DIR | TABLE.csv [--out DIR] [--residuals]
//!                                                           figures 1-4 (PNG, SVG, CSV, .py), fits.json;
//!                                                           with protocols.csv beside the table also
//!                                                           figR1-figR5, rheometer.json
//! rheodisk figures RUN_DIR [--out DIR]                      fig5_shear_band, fig5_space_time, band.json
//! rheodisk figures --stress RUN... [--flow-curve CAMPAIGN_DIR | TABLE.csv] [--out DIR]
//!                                                           figS1_stress_control, stress_control.json
//! ```
//!
//! A folder holding `profile.csv` or `profiles.csv` is a run folder; any
//! other folder is a campaign folder (its `table.csv` is read).

use anyhow::{Context, Result};
use clap::Args;
use rheodisk_campaign::protocol_table::PROTOCOL_TABLE_FILE;
use rheodisk_campaign::table::TABLE_FILE;
use rheodisk_figures::Report;
use rheodisk_figures::runs::{PROFILE_FILE, PROFILES_FILE};
use std::path::{Path, PathBuf};

/// Options of `rheodisk figures`.
#[derive(Args, Debug)]
pub struct FiguresArgs {
    /// A run folder with profile.csv or profiles.csv (figure 5), a campaign
    /// folder (its table.csv: figures 1-4) or a campaign table CSV file.
    #[arg(required_unless_present = "stress")]
    pub dir: Option<PathBuf>,
    /// Folder for the figures and their JSON file (default: figures/ in the
    /// run folder, beside the table, or beside the first --stress run).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Stress-controlled run folders for supplemental figure 1 (one curve
    /// each).
    #[arg(long, num_args = 1.., value_name = "RUN")]
    pub stress: Vec<PathBuf>,
    /// Campaign folder or table CSV whose flow curve at the runs' (phi, u)
    /// goes beside the --stress runs.
    #[arg(long, value_name = "TABLE", requires = "stress")]
    pub flow_curve: Option<PathBuf>,
    /// Add a residual panel, (sigma - fit) / error, under the flow curves of
    /// figures 1a and 1b.
    #[arg(long)]
    pub residuals: bool,
}

/// The table file of a campaign folder or table path.
fn table_path(p: &Path) -> PathBuf {
    if p.is_dir() {
        p.join(TABLE_FILE)
    } else {
        p.to_owned()
    }
}

fn is_run_dir(p: &Path) -> bool {
    p.is_dir() && (p.join(PROFILE_FILE).is_file() || p.join(PROFILES_FILE).is_file())
}

fn read_table(path: &Path) -> Result<Vec<rheodisk_campaign::TableRow>> {
    rheodisk_figures::read_table(path).with_context(|| {
        format!(
            "reading the campaign table {} (run `rheodisk sweep` first, or `rheodisk sweep DIR --collect`)",
            path.display()
        )
    })
}

/// `rheodisk figures`.
pub fn run(args: &FiguresArgs) -> Result<()> {
    if let Some(dir) = &args.dir {
        if is_run_dir(dir) {
            let out = args.out.clone().unwrap_or_else(|| dir.join("figures"));
            let report = rheodisk_figures::band::draw_band_figures(dir, &out)
                .with_context(|| format!("drawing the band figures of {}", dir.display()))?;
            print(&report, "numbers");
        } else {
            let table = table_path(dir);
            let rows = read_table(&table)?;
            let out = args.out.clone().unwrap_or_else(|| {
                table
                    .parent()
                    .map_or_else(|| PathBuf::from("figures"), |p| p.join("figures"))
            });
            let folder = table.parent().unwrap_or(Path::new("."));
            let protocols = folder.join(PROTOCOL_TABLE_FILE);
            // A campaign of protocol grids only has an empty table.csv.
            if !rows.is_empty() || !protocols.is_file() {
                let options = rheodisk_figures::FigureOptions {
                    residual_panel: args.residuals,
                };
                let report = rheodisk_figures::draw_figures_with(&rows, &out, &options)
                    .with_context(|| format!("drawing the figures into {}", out.display()))?;
                print(&report, "fits");
            }
            if protocols.is_file() {
                let prows = rheodisk_campaign::protocol_table::read(&protocols)
                    .with_context(|| format!("reading {}", protocols.display()))?;
                let workspace = folder.join(rheodisk_campaign::sweep::WORKSPACE_DIR);
                let report = rheodisk_figures::rheometer::draw_rheometer_figures(
                    &prows,
                    workspace.is_dir().then_some(workspace.as_path()),
                    &out,
                )
                .with_context(|| format!("drawing the rheometer figures into {}", out.display()))?;
                print(&report, "numbers");
            }
        }
    }
    if !args.stress.is_empty() {
        let rows = args
            .flow_curve
            .as_deref()
            .map(|p| read_table(&table_path(p)))
            .transpose()?;
        let out = args.out.clone().unwrap_or_else(|| {
            args.stress[0]
                .parent()
                .map_or_else(|| PathBuf::from("figures"), |p| p.join("figures"))
        });
        let report =
            rheodisk_figures::stress::draw_stress_control(&args.stress, rows.as_deref(), &out)
                .with_context(|| {
                    format!("drawing the stress-control figure into {}", out.display())
                })?;
        print(&report, "numbers");
    }
    Ok(())
}

fn print(report: &Report, json: &str) {
    for note in &report.notes {
        println!("{note}");
    }
    for d in &report.drawn {
        let files: Vec<String> = d.files.iter().map(|f| f.display().to_string()).collect();
        println!("drew    {}: {} ({})", d.name, d.title, files.join(", "));
    }
    for s in &report.skipped {
        println!("skipped {}: {}", s.name, s.reason);
    }
    println!("{json}: {}", report.fits.display());
}
