//! Settings, options and outcome of `study certify`: how hard the certification tries, what
//! it is asked to do and what it did.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::super::definition::{Shard, StudyDefinition};
use super::super::starts::START_SEED;
use crate::optimise::certificate::CertificateSettings;
use crate::optimise::OptimiserKind;

/// How hard the certification tries.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CertifySettings {
    /// Latin-hypercube starts per case besides the reference (and the d3 embeddings).
    pub lhs_starts: usize,
    /// Optimisers run from every start, each to its own stopping rule.
    pub optimisers: Vec<OptimiserKind>,
    /// Budget per run, simulation-equivalents (generous: a safety net, not the rule).
    pub budget: f64,
    /// Budget of each polishing run.
    pub polish_budget: f64,
    /// Polishing rounds at most (SCP, then Hooke–Jeeves), repeated while the certificate's
    /// local checks fail.
    pub polish_rounds: usize,
    /// Values per free parameter of the constant-seat grid among the starts (bounds
    /// included; d3 evaluates its square).
    pub constant_grid: usize,
    /// Half-width of the hops of the last batch of further starts, as a fraction of each
    /// variable's range.
    pub hop_radius: f64,
    /// Seed of the Latin hypercube (mixed with the case id).
    pub seed: u64,
    /// The certificate's thresholds.
    pub certificate: CertificateSettings,
}

impl CertifySettings {
    /// The full certification: 4 Latin-hypercube starts, SCP and the multi-fidelity trust region
    /// (docs/design.md#12-multi-fidelity-optimisation) from each, both to their own stopping rule
    /// (800 simulations per run as a safety net: SCP stopped at ≤ 450 on every case measured), up
    /// to 3 polishing rounds of 600; among the starts the best constant seat of a 9-value grid per
    /// free parameter (81 seats for d3), and hops of ±0.2 of the box as the last further batch.
    /// L-BFGS is left out: its relative cost tolerance (1e-12) is rarely met, so it spends any
    /// budget (213–981 CPU s per case with 3000 on the first four smooth cases, against SCP's
    /// 11–164) and improved SCP's best once, by 5e-10 relative.
    pub fn full() -> Self {
        CertifySettings {
            lhs_starts: 4,
            optimisers: ["scp", "multi-fidelity"]
                .iter()
                .filter_map(|n| OptimiserKind::named(n))
                .collect(),
            budget: 800.0,
            polish_budget: 600.0,
            polish_rounds: 3,
            constant_grid: 9,
            hop_radius: 0.2,
            seed: START_SEED,
            certificate: CertificateSettings::default(),
        }
    }

    /// A smoke test of the pipeline: 1 Latin-hypercube start, SCP only, `budget` per run,
    /// one polishing round (its certificates will mostly fail: not a certification).
    pub fn quick(budget: f64) -> Self {
        CertifySettings {
            lhs_starts: 1,
            optimisers: OptimiserKind::named("scp").into_iter().collect(),
            budget,
            polish_budget: budget,
            polish_rounds: 1,
            constant_grid: 2,
            ..Self::full()
        }
    }
}

/// Options of `study certify`.
#[derive(Clone, Debug)]
pub struct CertifyOptions {
    /// The study whose cases are certified.
    pub definition: StudyDefinition,
    /// Only this case id (e.g. "smooth-omega1-d3").
    pub case: Option<String>,
    /// Settings.
    pub settings: CertifySettings,
    /// Folder of the case files.
    pub out: PathBuf,
    /// Where best-known.json is assembled once every case is certified.
    pub best_known: PathBuf,
    /// Only this slice of the (bump, criterion) groups.
    pub shard: Option<Shard>,
    /// The command line, recorded in the file.
    pub command: String,
    /// Raised by Ctrl-C.
    pub interrupt: Arc<AtomicBool>,
}

/// What a certify run did.
#[derive(Clone, Debug, Default)]
pub struct CertifyOutcome {
    /// Cases certified now.
    pub certified: Vec<String>,
    /// Cases skipped because their file existed.
    pub skipped: usize,
    /// Whether the run was interrupted.
    pub interrupted: bool,
    /// Whether best-known.json was written.
    pub assembled: bool,
    /// Wall seconds.
    pub wall_seconds: f64,
}
