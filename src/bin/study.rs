//! The `study` command line (docs/design.md#10-outputs): one subcommand per job, each in its own file under
//! `src/bin/study/` with its arguments and what it prints — `model` (inspect a vehicle),
//! `simulate`, `evaluate`, `optimise`, `compare-optimisers`, `merge`, `robustness`, `dataset`,
//! `certify`, `limit`, `control`, `seat-test`, `train` and `ensemble`. The library (`seatopt::study`) takes options and returns outcomes;
//! only this binary parses arguments and prints.

use std::io::Write;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};

// One file per command in src/bin/study/ (this file is the crate root Cargo.toml names, so
// each module says where its file is).
#[path = "study/certify.rs"]
mod certify;
#[path = "study/common.rs"]
mod common;
#[path = "study/compare_optimisers.rs"]
mod compare_optimisers;
#[path = "study/control.rs"]
mod control;
#[path = "study/dataset.rs"]
mod dataset;
#[path = "study/ensemble.rs"]
mod ensemble;
#[path = "study/evaluate.rs"]
mod evaluate;
#[path = "study/limit.rs"]
mod limit;
#[path = "study/merge.rs"]
mod merge;
#[path = "study/model.rs"]
mod model;
#[path = "study/optimise.rs"]
mod optimise;
#[path = "study/robustness.rs"]
mod robustness;
#[path = "study/seat_test.rs"]
mod seat_test;
#[path = "study/simulate.rs"]
mod simulate;
#[cfg(feature = "train")]
#[path = "study/train.rs"]
mod train;

/// Ride-comfort dynamic optimisation of a driver seat on a fire-truck model.
#[derive(Parser)]
#[command(name = "study", version)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Inspect a vehicle: summary, URDF export, mass matrix and bias at a state
    Model(model::ModelArgs),
    /// Simulate the bump manoeuvre and write signals, summary and a seat-acceleration plot
    Simulate(simulate::SimulateArgs),
    /// Evaluate every criterion (Ω1, Ω2, Ω_ref, a_w, VDV, peak) for a seat schedule
    Evaluate(evaluate::EvaluateArgs),
    /// Optimise the seat damping/stiffness schedule with one method
    Optimise(optimise::OptimiseArgs),
    /// Run the paper's analysis (Tables 1–2, Figs. 10–15) and compare the optimisers
    CompareOptimisers(compare_optimisers::CompareArgs),
    /// Build the tables and figures from the result folders of sharded runs
    Merge(merge::MergeArgs),
    /// Robustness of the optimised seats across speeds, bumps, drivers and ISO 8608 roads
    Robustness(robustness::RobustnessArgs),
    /// Training set for a real-time controller: optimised schedules, or the MPC in closed loop
    Dataset(dataset::DatasetArgs),
    /// Train the learned policy on the MPC dataset (candle, CPU)
    #[cfg(feature = "train")]
    Train(train::TrainArgs),
    /// Several trained policies as one whose command is the mean of theirs (an ensemble)
    Ensemble(ensemble::EnsembleArgs),
    /// Find and certify the best-known optimum f* of every case (studies/best-known.json)
    Certify(certify::CertifyArgs),
    /// The semi-active limit: optimal c(t), d(t) on a fine grid, beside the parametrised seats
    Limit(limit::LimitArgs),
    /// Real-time controllers (skyhook … MPC) on every scenario against the admissible limit
    Control(control::ControlArgs),
    /// The seat alone on a shaker: SEAT, transmissibility and end stops under the standard inputs
    SeatTest(seat_test::SeatTestArgs),
}

fn main() -> ExitCode {
    if env!("SEATOPT_OPT_LEVEL") == "0" {
        eprintln!(
            "warning: this `study` was built without optimisation (opt-level 0), so each \
             simulation takes over 100 times as long; run it as `cargo run --release --bin \
             study -- …`, or keep `opt-level = 2` in Cargo.toml's [profile.dev]"
        );
    }
    if let Err(e) = seatopt::check_cpu() {
        eprintln!("error: {e}");
        return ExitCode::FAILURE;
    }
    let cli = Cli::parse();
    match run(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", error_text(&e));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes joined by ": " (no message repeats its source's text, so each
/// cause, and each path, appears once).
fn error_text(e: &anyhow::Error) -> String {
    e.chain()
        .map(|cause| cause.to_string())
        .collect::<Vec<_>>()
        .join(": ")
}

fn run(command: Command) -> Result<()> {
    match command {
        Command::Model(args) => model::run(&args),
        Command::Simulate(args) => simulate::run(&args),
        Command::Evaluate(args) => evaluate::run(&args),
        Command::Optimise(args) => optimise::run(&args),
        Command::CompareOptimisers(args) => compare_optimisers::run(&args),
        Command::Merge(args) => merge::run(&args),
        Command::Robustness(args) => robustness::run(&args),
        Command::Dataset(args) => dataset::run(&args),
        Command::Ensemble(args) => ensemble::run(&args),
        #[cfg(feature = "train")]
        Command::Train(args) => train::run(&args),
        Command::Certify(args) => certify::run(&args),
        Command::Limit(args) => limit::run(&args),
        Command::Control(args) => control::run(&args),
        Command::SeatTest(args) => args.run(),
    }
}

/// A flag raised by Ctrl-C, after printing `message` (what the interrupted command keeps).
fn interrupt_flag(message: &'static str) -> Result<Arc<AtomicBool>> {
    let interrupt = Arc::new(AtomicBool::new(false));
    let flag = interrupt.clone();
    ctrlc::set_handler(move || {
        eprintln!("interrupt: {message}");
        flag.store(true, Ordering::SeqCst);
    })
    .context("installing the Ctrl-C handler")?;
    Ok(interrupt)
}

/// Writes `text` to standard output.
fn write_stdout(text: &str) -> Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .context("cannot write to standard output")
}
