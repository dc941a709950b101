//! The learned policy (docs/policy.md): the MPC's closed-loop dataset on training roads
//! ([`episodes`], [`data`]), its imitation by a small network ([`train`], candle), and
//! `study train`'s outputs — the policy file, the training curve and a report — and a
//! policy's evaluation on one case ([`evaluate`]).

pub mod data;
pub mod episodes;
pub mod evaluate;
#[cfg(feature = "train")]
pub mod train;

#[cfg(feature = "train")]
pub use self::training::{run_train, TrainOptions, TrainRun};

#[cfg(feature = "train")]
mod training {
    use std::fmt::Write as _;
    use std::path::PathBuf;

    use super::train::{read_examples, train, TrainOutcome, TrainSettings};
    use crate::control::policy::{EndStopFilter, EndStopGuard, PolicyProvenance};
    use crate::figures::{write_svg, Figure, Series, SeriesStyle};
    use crate::simulation::controlled::ControlSettings;
    use crate::study::certify::commit;
    use crate::study::error::{Result, StudyError};
    use crate::study::io::{write_json_atomic, write_text_atomic};

    /// Options of `study train`.
    #[derive(Clone, Debug)]
    pub struct TrainOptions {
        /// The dataset folders (their `policy-shard-*.csv`): the MPC's own, then any
        /// aggregated ones.
        pub data: Vec<PathBuf>,
        /// Output folder: policy.json, training_curve.svg, training.md, curve.csv.
        pub out: PathBuf,
        /// Training settings.
        pub settings: TrainSettings,
        /// The end-stop guard written into the policy file (not used in training).
        pub end_stop_guard: Option<EndStopGuard>,
        /// The end-stop filter written into the policy file (not used in training).
        pub end_stop_filter: Option<EndStopFilter>,
    }

    /// What `study train` wrote.
    #[derive(Clone, Debug)]
    pub struct TrainRun {
        /// The training's outcome.
        pub outcome: TrainOutcome,
        /// The policy file.
        pub policy: PathBuf,
        /// Files written.
        pub written: Vec<PathBuf>,
    }

    /// Reads the dataset, trains and writes the outputs.
    pub fn run_train(opts: &TrainOptions) -> Result<TrainRun> {
        let bounds = ControlSettings::default();
        let (c, d) = (bounds.stiffness_bounds, bounds.damping_bounds);
        let data = read_examples(&opts.data, c, d)?;
        let args: Vec<String> = std::env::args().skip(1).collect();
        let provenance = PolicyProvenance {
            command: format!("study {}", args.join(" ")),
            commit: commit(),
            ..PolicyProvenance::default()
        };
        let mut outcome = train(&data, &opts.settings, (c, d), provenance)?;
        outcome.policy.end_stop_guard = opts.end_stop_guard;
        outcome.policy.end_stop_filter = opts.end_stop_filter;
        outcome.policy.validate()?;
        let policy = opts.out.join("policy.json");
        write_json_atomic(&policy, &outcome.policy)?;
        let mut csv = String::from("epoch,training_loss,validation_loss\n");
        for (e, t, v) in &outcome.curve {
            writeln!(csv, "{e},{t:e},{v:e}").expect("write to a String");
        }
        let curve = opts.out.join("curve.csv");
        write_text_atomic(&curve, &csv)?;
        let mut fig = Figure::new(
            "Imitation of the MPC: loss per epoch",
            "epoch",
            "mean square of the unit commands (c, d) [-]",
        )
        .with_series(Series::new(
            "training (mini-batch mean)",
            outcome
                .curve
                .iter()
                .map(|&(e, t, _)| (e as f64, t))
                .collect(),
            SeriesStyle::Line,
        ))
        .with_series(Series::new(
            "validation (held-out roads)",
            outcome
                .curve
                .iter()
                .map(|&(e, _, v)| (e as f64, v))
                .collect(),
            SeriesStyle::Line,
        ));
        let top = outcome
            .curve
            .iter()
            .map(|c| c.1.max(c.2))
            .fold(0.0, f64::max);
        fig.y_range = Some((0.0, 1.05 * top));
        let svg = opts.out.join("training_curve.svg");
        write_svg(&fig, &svg).map_err(|e| StudyError::Design(e.to_string()))?;
        let p = &outcome.policy.provenance;
        let mut md = String::from("# Training of the learned policy\n\n");
        writeln!(
            md,
            "Written by `{}` at commit {}.\n\nData: {} files, SHA-256 over all {} ({} training and {} \
             validation examples, split by episode). Network: {} inputs, hidden {:?}, tanh, \
             sigmoid outputs; Adam, learning rate {}, batch {}, {} epochs, seed {}.\n\n\
             Best validation loss {:.5} at epoch {} (kept); training took {:.1} s wall.\n",
            p.command,
            p.commit,
            data.files.len(),
            p.data_checksum,
            p.examples.0,
            p.examples.1,
            crate::control::policy::INPUTS,
            opts.settings.hidden,
            opts.settings.learning_rate,
            opts.settings.batch,
            opts.settings.epochs,
            p.seed,
            p.validation_loss,
            outcome.best_epoch,
            outcome.wall_seconds
        )
        .expect("write to a String");
        if let Some(g) = opts.end_stop_guard {
            writeln!(
                md,
                "End-stop guard in the file (not trained): damping raised towards the largest \
                 from {} mm to {} mm of travel towards a stop.",
                g.onset_m * 1e3,
                g.stop_m * 1e3
            )
            .expect("write to a String");
        }
        if let Some(f) = opts.end_stop_filter {
            writeln!(
                md,
                "End-stop filter in the file (not trained): the seat predicted {} ms ahead \
                 kept within {} mm of travel by the least damping that does.",
                f.horizon_s * 1e3,
                f.limit_m * 1e3
            )
            .expect("write to a String");
        }
        let report = opts.out.join("training.md");
        write_text_atomic(&report, &md)?;
        Ok(TrainRun {
            outcome,
            policy: policy.clone(),
            written: vec![policy, curve, svg, report],
        })
    }
}
