//! `rheodisk figures`: the study's figures from a campaign table.

use anyhow::{Context, Result};
use clap::Args;
use rheodisk_campaign::table::TABLE_FILE;
use std::path::PathBuf;

/// Options of `rheodisk figures`.
#[derive(Args, Debug)]
pub struct FiguresArgs {
    /// A campaign folder (its table.csv is read) or a campaign table CSV file.
    pub dir: PathBuf,
    /// Folder for the figures and fits.json (default: figures/ beside the table).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `rheodisk figures`.
pub fn run(args: &FiguresArgs) -> Result<()> {
    let table = if args.dir.is_dir() {
        args.dir.join(TABLE_FILE)
    } else {
        args.dir.clone()
    };
    let rows = rheodisk_figures::read_table(&table).with_context(|| {
        format!(
            "reading the campaign table {} (run `rheodisk sweep` first, or `rheodisk sweep DIR --collect`)",
            table.display()
        )
    })?;
    let out = args.out.clone().unwrap_or_else(|| {
        table
            .parent()
            .map_or_else(|| PathBuf::from("figures"), |p| p.join("figures"))
    });
    let report = rheodisk_figures::draw_figures(&rows, &out)
        .with_context(|| format!("drawing the figures into {}", out.display()))?;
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
    println!("fits: {}", report.fits.display());
    Ok(())
}
