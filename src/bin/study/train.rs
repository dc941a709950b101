//! `study train` (docs/policy.md#training): the learned policy from the MPC dataset.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use seatopt::control::policy::{EndStopFilter, EndStopGuard};
use seatopt::study::policy::train::TrainSettings;
use seatopt::study::policy::{run_train, TrainOptions};

/// Arguments of `study train`.
#[derive(Args, Debug)]
pub struct TrainArgs {
    /// A dataset folder holding policy-shard-*.csv (`study dataset --source mpc`'s dataset/);
    /// repeat it to train on several (dataset aggregation)
    #[arg(
        long,
        value_name = "DIR",
        default_value = "results/policy-data/dataset"
    )]
    data: Vec<PathBuf>,
    /// Output folder: policy.json, curve.csv, training_curve.svg, training.md
    #[arg(long, value_name = "DIR", default_value = "results/train")]
    out: PathBuf,
    /// A short training (3 epochs; tests)
    #[arg(long)]
    quick: bool,
    /// Epochs (default 60; quick 3)
    #[arg(long)]
    epochs: Option<usize>,
    /// Seed of the initialisation and the batches
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Hidden layer widths, e.g. 64,64
    #[arg(long, value_delimiter = ',', default_value = "64,64")]
    hidden: Vec<usize>,
    /// Weight k of the bump passages: an example's squared error counts 1 + k·x̂² (x̂ the
    /// normalised floor acceleration); 0 unweighted
    #[arg(long, default_value_t = 0.0)]
    floor_weight: f64,
    /// Weight k of the seat's peaks: an example's squared error counts a further k·ŝ² (ŝ
    /// the normalised seat acceleration); 0 unweighted
    #[arg(long, default_value_t = 0.0)]
    seat_weight: f64,
    /// End-stop guard written into the policy file, ONSET_MM,STOP_MM (e.g. 65,75): moving
    /// towards a stop beyond ONSET_MM of travel, the damping rises to the largest at STOP_MM
    #[arg(long, value_delimiter = ',', value_name = "ONSET_MM,STOP_MM")]
    end_stop_guard: Option<Vec<f64>>,
    /// End-stop filter written into the policy file, LIMIT_MM,HORIZON_MS (e.g. 72,200): the
    /// damping raised just enough to keep the seat predicted HORIZON_MS ahead within LIMIT_MM
    #[arg(long, value_delimiter = ',', value_name = "LIMIT_MM,HORIZON_MS")]
    end_stop_filter: Option<Vec<f64>>,
}

/// `study train`: trains and prints where the policy went.
pub fn run(args: &TrainArgs) -> Result<()> {
    let defaults = TrainSettings::default();
    let settings = TrainSettings {
        epochs: args
            .epochs
            .unwrap_or(if args.quick { 3 } else { defaults.epochs }),
        seed: args.seed,
        hidden: args.hidden.clone(),
        floor_weight: args.floor_weight,
        seat_weight: args.seat_weight,
        ..defaults
    };
    let end_stop_guard = match args.end_stop_guard.as_deref() {
        None => None,
        Some(&[onset, stop]) => Some(EndStopGuard {
            onset_m: onset * 1e-3,
            stop_m: stop * 1e-3,
        }),
        Some(other) => {
            anyhow::bail!("--end-stop-guard: expected ONSET_MM,STOP_MM (two values), got {other:?}")
        }
    };
    let end_stop_filter = match args.end_stop_filter.as_deref() {
        None => None,
        Some(&[limit, horizon]) => Some(EndStopFilter {
            limit_m: limit * 1e-3,
            horizon_s: horizon * 1e-3,
        }),
        Some(other) => anyhow::bail!(
            "--end-stop-filter: expected LIMIT_MM,HORIZON_MS (two values), got {other:?}"
        ),
    };
    let r = run_train(&TrainOptions {
        data: args.data.clone(),
        out: args.out.clone(),
        settings,
        end_stop_guard,
        end_stop_filter,
    })?;
    let p = &r.outcome.policy.provenance;
    println!(
        "train: {} + {} examples, best validation loss {:.5} at epoch {} of {}, {:.1} s wall; \
         wrote {}",
        p.examples.0,
        p.examples.1,
        p.validation_loss,
        r.outcome.best_epoch,
        r.outcome.curve.len(),
        r.outcome.wall_seconds,
        r.written
            .iter()
            .map(|w| w.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(())
}
