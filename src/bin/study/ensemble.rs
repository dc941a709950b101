//! `study ensemble` (docs/policy.md#ensembles): several trained policies as one file whose
//! command is the mean of their networks'.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use seatopt::control::policy::PolicyFile;
use seatopt::study::io::write_json_atomic;

/// Arguments of `study ensemble`.
#[derive(Args, Debug)]
pub struct EnsembleArgs {
    /// A policy file (`study train`'s policy.json); repeat it for each network, the first
    /// giving the normalisation, bounds, end-stop guard and provenance
    #[arg(long, value_name = "POLICY.json", required = true)]
    policy: Vec<PathBuf>,
    /// The ensemble's policy file
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
}

/// `study ensemble`: reads, checks and combines the files, and writes the ensemble.
pub fn run(args: &EnsembleArgs) -> Result<()> {
    let files = args
        .policy
        .iter()
        .map(|p| Ok((p.clone(), PolicyFile::read(p)?)))
        .collect::<Result<Vec<_>>>()?;
    let ensemble = PolicyFile::ensemble(&files)?;
    write_json_atomic(&args.out, &ensemble)?;
    let seeds: Vec<String> = std::iter::once(&ensemble.provenance)
        .chain(ensemble.members.iter().map(|m| &m.provenance))
        .map(|p| format!("seed {} (validation loss {:.5})", p.seed, p.validation_loss))
        .collect();
    println!(
        "ensemble: {} networks, {}; wrote {}",
        files.len(),
        seeds.join(", "),
        args.out.display()
    );
    Ok(())
}
