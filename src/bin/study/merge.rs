//! `study merge`: the tables and figures from the result folders of sharded runs.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use seatopt::study::commands::compare::{self, MergeOptions};

use crate::compare_optimisers::print_report;

/// Arguments of `study merge`.
#[derive(Args)]
pub struct MergeArgs {
    /// Result folders of the shards
    #[arg(required = true, value_name = "DIR")]
    dirs: Vec<PathBuf>,
    /// Study definition the shards ran (default: the built-in paper study)
    #[arg(long, value_name = "FILE")]
    study: Option<PathBuf>,
    /// Folder for the merged run files and tables [default: results]
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Folder for the SVG figures [default: figures with the default --out, else OUT/figures]
    #[arg(long, value_name = "DIR")]
    figures: Option<PathBuf>,
    /// Certified optima for the benchmark protocol (benchmark.md/csv, data profiles, gaps)
    #[arg(long, value_name = "FILE", default_value = "studies/best-known.json")]
    best_known: PathBuf,
    /// Also write the results document (header, tables, benchmark) to FILE
    #[arg(long, value_name = "FILE")]
    results_document: Option<PathBuf>,
}

/// `study merge`: merges the shards and prints the summary.
pub fn run(args: &MergeArgs) -> Result<()> {
    let (out, figures) =
        compare::figures_folder(args.out.as_deref(), args.figures.as_deref(), false);
    let r = compare::merge(&MergeOptions {
        dirs: args.dirs.clone(),
        study: args.study.clone(),
        out: out.clone(),
        figures: figures.clone(),
        best_known: Some(args.best_known.clone()),
        results_document: args.results_document.clone(),
    })?;
    print_report(&r, &out, &figures);
    Ok(())
}
