//! The `study` command line (DESIGN §10): one subcommand per job — `model` (inspect a
//! vehicle), `simulate`, `evaluate`, `optimise`, `compare-optimisers` and `merge`. It only
//! parses arguments, calls `seatopt::study::commands` and prints what they return.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::{Context, Result};
use clap::{ArgGroup, Args, Parser, Subcommand, ValueEnum};
use seatopt::objective::variables::VariableSet;
use seatopt::objective::CriterionKind;
use seatopt::optimise::{OptimiserKind, ProgressObserver, REGISTRY};
use seatopt::simulation::integrator::IntegratorKind;
use seatopt::simulation::manoeuvre::ManoeuvreSettings;
use seatopt::simulation::road::{Road, DEFAULT_DX};
use seatopt::study::commands::compare::{self, CompareOptions, CompareOutcome, MergeOptions};
use seatopt::study::commands::evaluate::{self, EvaluateOptions};
use seatopt::study::commands::model::{self as model_command, Formulation as Eom};
use seatopt::study::commands::optimise::{self, OptimiseOptions};
use seatopt::study::commands::simulate::{self, SimulateOptions};
use seatopt::study::definition::Shard;
use seatopt::study::inputs::{load_vehicle, parse_vector};

#[path = "study/control.rs"]
mod control;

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
    Model(ModelArgs),
    /// Simulate the bump manoeuvre and write signals, summary and a seat-acceleration plot
    Simulate(SimulateArgs),
    /// Evaluate every criterion (Ω1, Ω2, Ω_ref, a_w, VDV, peak) for a seat schedule
    Evaluate(EvaluateArgs),
    /// Optimise the seat damping/stiffness schedule with one method
    Optimise(OptimiseArgs),
    /// Run the paper's analysis (Tables 1–2, Figs. 10–15) and compare the optimisers
    CompareOptimisers(CompareArgs),
    /// Build the tables and figures from the result folders of sharded runs
    Merge(MergeArgs),
    /// Robustness of the optimised seats across speeds, bumps, drivers and ISO 8608 roads
    Robustness(seatopt::study::robustness::cli::RobustnessArgs),
    /// Training set for a real-time controller: bump shapes × speeds with optimised schedules
    Dataset(seatopt::study::dataset::DatasetArgs),
    /// Find and certify the best-known optimum f* of every case (studies/best-known.json)
    Certify(seatopt::study::certify::cli::CertifyArgs),
    /// The semi-active limit: optimal c(t), d(t) on a fine grid, beside the parametrised seats
    Limit(seatopt::study::limit::cli::LimitArgs),
    /// Real-time controllers (skyhook … MPC) on every scenario against the admissible limit
    Control(control::ControlArgs),
}

/// Arguments of `study model`; exactly one of --summary, --urdf, --dynamics.
#[derive(Args)]
#[command(group(ArgGroup::new("output").required(true).args(["summary", "urdf", "dynamics"])))]
struct ModelArgs {
    /// Vehicle description (TOML); default: the built-in fire truck
    #[arg(long, value_name = "FILE")]
    vehicle: Option<PathBuf>,
    /// Print bodies, coordinates, total and sprung mass and centres of mass at q = 0
    #[arg(long)]
    summary: bool,
    /// With --summary: print JSON instead of text
    #[arg(long, requires = "summary")]
    json: bool,
    /// Write the tree as URDF to this file ('-': standard output)
    #[arg(long, value_name = "OUT.urdf")]
    urdf: Option<PathBuf>,
    /// Print {coordinates, mass_matrix, bias} as JSON at --q, --qd (A q̈ + bias = Q)
    #[arg(long, requires = "q")]
    dynamics: bool,
    /// Generalized coordinates, comma-separated, in q order
    #[arg(
        long,
        value_name = "V1,V2,…",
        allow_hyphen_values = true,
        requires = "dynamics"
    )]
    q: Option<String>,
    /// Generalized velocities, comma-separated (default: zeros)
    #[arg(
        long,
        value_name = "V1,V2,…",
        allow_hyphen_values = true,
        requires = "dynamics"
    )]
    qd: Option<String>,
    /// Which evaluation of A and the bias to use
    #[arg(long, value_enum, default_value_t = Formulation::Recursive, requires = "dynamics")]
    formulation: Formulation,
}

/// The two evaluations of the equations of motion (DESIGN §1).
#[derive(Clone, Copy, ValueEnum)]
enum Formulation {
    /// The paper's trace formulation with homogeneous transformations (the reference)
    Trace,
    /// Composite-rigid-body + recursive Newton–Euler (the fast path)
    Recursive,
}

/// The integrator and its step, shared by simulate, evaluate and optimise.
#[derive(Args)]
struct IntegrationArgs {
    /// Integration step, s (default: the integrator's, 0.004 for etdrk4-substeps, 0.00125 for
    /// the others)
    #[arg(long, value_name = "S")]
    step: Option<f64>,
    /// Integrator: rk4 (the paper's), rk4-frozen-mass, etdrk4, etdrk4-substeps (default)
    #[arg(long, value_name = "NAME", default_value = "etdrk4-substeps")]
    integrator: IntegratorKind,
}

impl IntegrationArgs {
    /// The manoeuvre settings of these arguments, the rest at their defaults.
    fn settings(&self) -> ManoeuvreSettings {
        ManoeuvreSettings {
            step: self.step.unwrap_or(self.integrator.default_step()),
            integrator: self.integrator,
            ..Default::default()
        }
    }
}

/// Arguments of `study simulate`.
#[derive(Args)]
struct SimulateArgs {
    /// Vehicle description (TOML); default: the built-in fire truck
    #[arg(long, value_name = "FILE")]
    vehicle: Option<PathBuf>,
    /// The road: smooth, sharp, or a CSV height profile (columns x,h in m)
    #[arg(long, default_value = "sharp", value_name = "smooth|sharp|PATH.csv")]
    bump: Road,
    /// Constant seat damping, N·s/m (default: the vehicle's reference, 1500)
    #[arg(long, value_name = "N")]
    seat_damping: Option<f64>,
    /// Constant seat stiffness, N/m (default: the vehicle's reference, 90000)
    #[arg(long, value_name = "N")]
    seat_stiffness: Option<f64>,
    #[command(flatten)]
    integration: IntegrationArgs,
    /// Simulated time, s
    #[arg(long, value_name = "S", default_value_t = 3.0)]
    duration: f64,
    /// Sample spacing of the built bump's road polyline, m (not used for a CSV profile)
    #[arg(long, value_name = "M", default_value_t = DEFAULT_DX)]
    dx: f64,
    /// Output folder for signals.csv, summary.json, seat_acceleration.svg
    #[arg(long, value_name = "DIR", default_value = "results/simulate")]
    out: PathBuf,
}

/// Arguments of `study evaluate`.
#[derive(Args)]
struct EvaluateArgs {
    /// Vehicle description (TOML); default: the built-in fire truck
    #[arg(long, value_name = "FILE")]
    vehicle: Option<PathBuf>,
    /// The road: smooth, sharp, or a CSV height profile
    #[arg(long, default_value = "sharp", value_name = "smooth|sharp|PATH.csv")]
    bump: Road,
    /// The criterion reported as "value": omega1, omega2 or omega-ref
    #[arg(long, default_value = "omega2")]
    criterion: CriterionKind,
    /// Decision variables x belongs to: d1 (damping), d2 (stiffness), d3 (both)
    #[arg(long, default_value = "d3")]
    variables: VariableSet,
    /// The node values, comma-separated (default: the reference seat)
    #[arg(
        long,
        value_name = "V1,V2,…",
        allow_hyphen_values = true,
        conflicts_with = "x_file"
    )]
    x: Option<String>,
    /// Read x from an optimiser's result.json
    #[arg(long, value_name = "result.json")]
    x_file: Option<PathBuf>,
    #[command(flatten)]
    integration: IntegrationArgs,
    /// Print JSON
    #[arg(long)]
    json: bool,
}

/// Arguments of `study optimise`.
#[derive(Args)]
struct OptimiseArgs {
    /// Vehicle description (TOML); default: the built-in fire truck
    #[arg(long, value_name = "FILE")]
    vehicle: Option<PathBuf>,
    /// The optimiser (every registered method)
    #[arg(long, default_value = "scp", value_parser = optimiser_parser())]
    optimiser: OptimiserKind,
    /// The minimised criterion: omega1, omega2 or omega-ref
    #[arg(long, default_value = "omega2")]
    criterion: CriterionKind,
    /// Decision variables: d1 (damping), d2 (stiffness), d3 (both)
    #[arg(long, default_value = "d3")]
    variables: VariableSet,
    /// The road: smooth, sharp, or a CSV height profile
    #[arg(long, default_value = "sharp", value_name = "smooth|sharp|PATH.csv")]
    bump: Road,
    /// Budget in simulation-equivalents (one full 3 s simulation = 1)
    #[arg(long, value_name = "N", default_value_t = 400.0)]
    budget: f64,
    #[command(flatten)]
    integration: IntegrationArgs,
    /// Output folder for result.json and history.csv
    #[arg(long, value_name = "DIR", default_value = "results/optimise")]
    out: PathBuf,
}

/// Arguments of `study compare-optimisers`.
#[derive(Args)]
struct CompareArgs {
    /// Study definition (TOML); default: the built-in paper study (studies/paper.toml)
    #[arg(long, value_name = "FILE")]
    study: Option<PathBuf>,
    /// Small budgets: a quick end-to-end check of the whole pipeline
    #[arg(long)]
    quick: bool,
    /// Results folder (run files, tables.md, tables.csv, timings.csv, results.json) [default: results]
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Folder for the SVG figures [default: figures with the default --out, else OUT/figures]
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

/// Arguments of `study merge`.
#[derive(Args)]
struct MergeArgs {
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

/// The registered optimisers as clap's possible values, each with its help line.
fn optimiser_parser() -> impl clap::builder::TypedValueParser<Value = OptimiserKind> {
    use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
    PossibleValuesParser::new(
        REGISTRY
            .iter()
            .map(|r| PossibleValue::new(r.name).help(r.help)),
    )
    .map(|name| name.parse::<OptimiserKind>().expect("a registered name"))
}

fn main() -> ExitCode {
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
        Command::Model(args) => model(&args),
        Command::Simulate(args) => simulate(&args),
        Command::Evaluate(args) => evaluate(&args),
        Command::Optimise(args) => optimise(&args),
        Command::CompareOptimisers(args) => compare(&args),
        Command::Merge(args) => merge(&args),
        Command::Robustness(args) => Ok(args.run()?),
        Command::Dataset(args) => Ok(args.run()?),
        Command::Certify(args) => Ok(args.run()?),
        Command::Limit(args) => Ok(args.run()?),
        Command::Control(args) => control::run(&args),
    }
}

fn simulate(args: &SimulateArgs) -> Result<()> {
    let opts = SimulateOptions {
        vehicle: args.vehicle.clone(),
        bump: args.bump.clone(),
        seat_damping: args.seat_damping,
        seat_stiffness: args.seat_stiffness,
        manoeuvre: ManoeuvreSettings {
            duration: args.duration,
            dx: args.dx,
            ..args.integration.settings()
        },
        out: args.out.clone(),
    };
    let s = simulate::simulate(&opts)?;
    println!(
        "{} bump, c = {} N/m, d = {} N·s/m: peak {:.3} m/s², RMS {:.3} m/s², Ω_ref {:.3}; {} steps of {} s in {:.3} CPU s",
        s.bump, s.seat_stiffness, s.seat_damping, s.peak_seat_acc_mps2, s.rms_seat_acc_mps2, s.criteria.omega_ref, s.steps, s.step, s.cpu_seconds
    );
    println!(
        "wrote {}/signals.csv, summary.json, seat_acceleration.svg",
        args.out.display()
    );
    Ok(())
}

fn evaluate(args: &EvaluateArgs) -> Result<()> {
    let opts = EvaluateOptions {
        vehicle: args.vehicle.clone(),
        bump: args.bump.clone(),
        criterion: args.criterion,
        variables: args.variables,
        x: args
            .x
            .as_deref()
            .map(|t| parse_vector("--x", t))
            .transpose()?,
        x_file: args.x_file.clone(),
        manoeuvre: args.integration.settings(),
    };
    let r = evaluate::evaluate(&opts)?;
    if args.json {
        return write_stdout(&(serde_json::to_string_pretty(&r)? + "\n"));
    }
    let rows = [
        ("value", r.value, r.criterion.as_str()),
        ("omega1", r.metrics.omega1, "(m/s²)²"),
        ("omega2", r.metrics.omega2, "m/s² · s^-3/4"),
        ("omega_ref", r.metrics.omega_ref, ""),
        ("a_w", r.metrics.a_w, "m/s² (ISO 2631-1 W_k)"),
        ("vdv", r.metrics.vdv, "m/s^1.75"),
        ("peak_acc", r.metrics.peak_acc, "m/s²"),
        ("evaluations", r.evaluations, "simulations"),
        ("cpu_seconds", r.cpu_seconds, "s"),
    ];
    for (name, v, unit) in rows {
        println!("{name:<12} {v:>14.6} {unit}");
    }
    Ok(())
}

fn optimise(args: &OptimiseArgs) -> Result<()> {
    let opts = OptimiseOptions {
        vehicle: args.vehicle.clone(),
        bump: args.bump.clone(),
        criterion: args.criterion,
        variables: args.variables,
        optimiser: args.optimiser,
        budget: args.budget,
        manoeuvre: args.integration.settings(),
        out: args.out.clone(),
    };
    let mut bar = ProgressObserver::new();
    let r = optimise::optimise(&opts, &mut [&mut bar])?;
    println!(
        "{} on {} {} {}: Ω_ref {:.3} → {:.3} (Δ = {:.2} %), {} = {:.4}; {:.1} simulations, {:.2} CPU s; {}",
        r.optimiser, r.bump, r.criterion, r.variables, r.omega_ref_before, r.omega_ref_after, r.delta_percent,
        r.criterion, r.criterion_value, r.evaluations, r.cpu_seconds, r.termination
    );
    println!("wrote {}/result.json, history.csv", args.out.display());
    Ok(())
}

fn compare(args: &CompareArgs) -> Result<()> {
    let interrupt = Arc::new(AtomicBool::new(false));
    let flag = interrupt.clone();
    ctrlc::set_handler(move || {
        eprintln!("interrupt: stopping the running optimisations (finished runs are kept)");
        flag.store(true, Ordering::SeqCst);
    })
    .context("installing the Ctrl-C handler")?;
    let (out, figures) = compare::figures_folder(args.out.as_deref(), args.figures.as_deref());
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

fn merge(args: &MergeArgs) -> Result<()> {
    let (out, figures) = compare::figures_folder(args.out.as_deref(), args.figures.as_deref());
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

/// The summary of a written report: best Δ per case and the paths written.
fn print_report(r: &CompareOutcome, out: &Path, figures: &Path) {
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

/// `study model`: one of the three outputs.
fn model(args: &ModelArgs) -> Result<()> {
    let model = load_vehicle(args.vehicle.as_deref())?;
    if args.summary {
        write_stdout(&model_command::summary(&model, args.json)?)
    } else if let Some(out) = &args.urdf {
        let text = model_command::urdf_text(&model);
        if out == Path::new("-") {
            return write_stdout(&text);
        }
        std::fs::write(out, text).with_context(|| format!("cannot write {}", out.display()))?;
        eprintln!(
            "wrote {} ({} joints, {} links)",
            out.display(),
            model.dof(),
            model.links.len() + 1
        );
        Ok(())
    } else {
        let q = args.q.as_deref().context("--dynamics needs --q")?;
        let formulation = match args.formulation {
            Formulation::Trace => Eom::Trace,
            Formulation::Recursive => Eom::Recursive,
        };
        let text = model_command::dynamics_json(&model, q, args.qd.as_deref(), formulation)?;
        write_stdout(&text)
    }
}

fn write_stdout(text: &str) -> Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .context("cannot write to standard output")
}
