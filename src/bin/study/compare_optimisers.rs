//! `study compare-optimisers`: the paper's analysis (Tables 1–2, Figs. 10–15) and the
//! optimiser comparison, resumable and shardable.

use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::Args;
use seatopt::study::commands::compare::{self, CompareOptions, CompareOutcome};
use seatopt::study::definition::Shard;

use crate::interrupt_flag;

/// Arguments of `study compare-optimisers`.
#[derive(Args)]
pub struct CompareArgs {
    /// Study definition (TOML); default: the built-in paper study (studies/paper.toml)
    #[arg(long, value_name = "FILE")]
    study: Option<PathBuf>,
    /// Small budgets: a quick end-to-end check of the whole pipeline
    #[arg(long)]
    quick: bool,
    /// Results folder (run files, tables.md, tables.csv, timings.csv, results.json) [default:
    /// results; results/quick with --quick]
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Folder for the SVG figures [default: figures for the default run (no --out, no
    /// --quick), else OUT/figures]
    #[arg(long, value_name = "DIR")]
    figures: Option<PathBuf>,
    /// Run only the k-th of N slices of the runs (e.g. a job-array index); merge afterwards
    #[arg(long, value_name = "k/N")]
    shard: Option<Shard>,
    /// Skip runs already finished in DIR (what every run does: finished runs are never redone)
    #[arg(long)]
    resume: bool,
    /// Certified optima for the benchmark protocol (benchmark.md/csv, data profiles, gaps)
    #[arg(long, value_name = "FILE", default_value = "studies/best-known.json")]
    best_known: PathBuf,
    /// Also write the results document (header, tables, benchmark) to FILE [default:
    /// docs/results.md for the default run only]
    #[arg(long, value_name = "FILE")]
    results_document: Option<PathBuf>,
}

/// `study compare-optimisers`: runs (or resumes) the study and prints the summary.
pub fn run(args: &CompareArgs) -> Result<()> {
    let interrupt = interrupt_flag("stopping the running optimisations (finished runs are kept)")?;
    let (out, figures) =
        compare::figures_folder(args.out.as_deref(), args.figures.as_deref(), args.quick);
    if args.resume {
        eprintln!("resuming: finished runs in {}/runs are kept", out.display());
    }
    let opts = CompareOptions {
        study: args.study.clone(),
        quick: args.quick,
        out: out.clone(),
        figures: figures.clone(),
        shard: args.shard,
        best_known: Some(args.best_known.clone()),
        // The README's default run (no --out, --figures, --quick or --shard) refreshes the
        // committed results document as it refreshes the committed figures.
        results_document: args.results_document.clone().or_else(|| {
            (args.out.is_none() && args.figures.is_none() && !args.quick && args.shard.is_none())
                .then(|| PathBuf::from(compare::DEFAULT_RESULTS_DOCUMENT))
        }),
    };
    let r = compare::compare(&opts, interrupt)?;
    let o = &r.outcome;
    println!(
        "{} runs: {} finished now, {} already done, {} interrupted",
        o.total, o.finished, o.skipped, o.interrupted
    );
    if o.interrupted > 0 {
        println!(
            "interrupted: rerun the same command to resume; finished runs are in {}/runs",
            out.display()
        );
        std::process::exit(130);
    }
    if r.report_written {
        print_report(&r, &out, &figures);
    } else {
        println!("shard done; build the tables with `study merge` over every shard's folder");
    }
    println!("wall time {:.1} s", o.wall_seconds);
    Ok(())
}

/// The summary of a written report: best Δ per case and the paths written.
pub fn print_report(r: &CompareOutcome, out: &Path, figures: &Path) {
    println!("best Δ per case:");
    for b in &r.best {
        println!(
            "  {:<22} {:>7.2} %  ({})",
            b.case, b.delta_percent, b.optimiser
        );
    }
    println!(
        "wrote {}/tables.md, tables.csv, timings.csv, results.json and {} figures in {}",
        out.display(),
        r.figures.len(),
        figures.display()
    );
}
