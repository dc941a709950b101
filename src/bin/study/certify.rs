//! `study certify` (docs/design.md#11-certified-optima-and-the-benchmark-protocol): the best-known
//! optimum f* of every case, certified, and `studies/best-known.json` assembled from the case
//! files.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use seatopt::study::certify::{merge, run_certify, CertifyOptions, CertifySettings};
use seatopt::study::commands::compare;
use seatopt::study::definition::Shard;

use crate::interrupt_flag;

/// Arguments of `study certify`.
#[derive(Args, Debug)]
pub struct CertifyArgs {
    /// Study definition (TOML); default: the built-in paper study
    #[arg(long, value_name = "FILE")]
    study: Option<PathBuf>,
    /// Only this case, e.g. smooth-omega1-d3 (a d3 case uses the d1/d2 files already there)
    #[arg(long, value_name = "ID")]
    case: Option<String>,
    /// Small budgets, one start and one optimiser: a smoke test, not a certification
    #[arg(long)]
    quick: bool,
    /// Folder of the case files (cases/<case>.json)
    #[arg(long, value_name = "DIR", default_value = "results/certify")]
    out: PathBuf,
    /// Where best-known.json is assembled (default: studies/best-known.json; with --quick
    /// <out>/best-known.json)
    #[arg(long, value_name = "FILE")]
    best_known: Option<PathBuf>,
    /// Only the k-th of N slices of the (bump, criterion) groups
    #[arg(long, value_name = "k/N")]
    shard: Option<Shard>,
    /// Assemble best-known.json from the case files of these shard folders (no new runs)
    #[arg(long, value_name = "DIR", num_args = 1..)]
    merge: Vec<PathBuf>,
}

/// `study certify`: certify, or merge shard folders.
pub fn run(args: &CertifyArgs) -> Result<()> {
    let interrupt = interrupt_flag("stopping; certified cases are kept")?;
    let definition = compare::load_definition(args.study.as_deref())?;
    let settings = match args.quick {
        true => CertifySettings::quick(definition.quick_budget),
        false => CertifySettings::full(),
    };
    let best_known = args.best_known.clone().unwrap_or_else(|| match args.quick {
        true => args.out.join("best-known.json"),
        false => PathBuf::from("studies/best-known.json"),
    });
    let opts = CertifyOptions {
        definition,
        case: args.case.clone(),
        settings,
        out: args.out.clone(),
        best_known,
        shard: args.shard,
        command: std::env::args().skip(1).collect::<Vec<_>>().join(" "),
        interrupt,
    };
    if !args.merge.is_empty() {
        let file = merge(&opts, &args.merge)?;
        println!(
            "wrote {} ({} cases, every certificate passed: {})",
            opts.best_known.display(),
            file.cases.len(),
            file.all_passed
        );
        return Ok(());
    }
    let o = run_certify(&opts)?;
    println!(
        "{} cases certified now, {} already done; wall time {:.1} s",
        o.certified.len(),
        o.skipped,
        o.wall_seconds
    );
    if o.interrupted {
        println!("interrupted: rerun the same command to resume");
        std::process::exit(130);
    }
    match o.assembled {
        true => println!("wrote {}", opts.best_known.display()),
        false => println!("not every case is certified yet; merge shards with --merge DIR…"),
    }
    Ok(())
}
