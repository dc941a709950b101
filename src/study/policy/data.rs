//! `study dataset --source mpc` (docs/policy.md#the-dataset): the closed-loop MPC episodes of
//! [`super::episodes`], run in parallel, each stored as `episodes/<id>.json` when it finishes
//! (a rerun resumes), then one CSV per shard (`dataset/policy-shard-k-of-N.csv`) and the
//! schema (`dataset/policy-schema.json`: every column with its unit, the generator's seed,
//! the command and commit, and the SHA-256 of every CSV file).

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::episodes::{episodes, run_episode, Episode, EpisodeCounts, EpisodeSpec};
use crate::control::policy::{input_names, PolicyFile, FORMAT, INPUTS};
use crate::objective::CriterionKind;
use crate::study::certify::commit;
use crate::study::control::definition::ControlStudy;
use crate::study::control::design_set;
use crate::study::definition::Shard;
use crate::study::error::{Context, Result, StudyError};
use crate::study::io::{read_stored_json, sha256_hex, write_json_atomic, write_text_atomic};
use crate::study::robustness::designs::DesignSet;

/// Options of the MPC dataset.
#[derive(Clone, Debug)]
pub struct PolicyDataOptions {
    /// A small set with the quick control study's designs (tests).
    pub quick: bool,
    /// Output folder (designs/, episodes/, dataset/).
    pub out: PathBuf,
    /// Only every N-th episode from the k-th.
    pub shard: Option<Shard>,
    /// Seed of the road generator.
    pub seed: u64,
    /// Episodes per criterion (None: 60 bumps + 15 roads; quick 2 + 1).
    pub counts: Option<EpisodeCounts>,
    /// A policy file that drives the seat while the MPC labels (dataset aggregation); None:
    /// the MPC drives.
    pub driver: Option<PathBuf>,
}

/// What a dataset run did.
#[derive(Clone, Debug)]
pub struct PolicyDataOutcome {
    /// Episodes run now.
    pub finished: usize,
    /// Episodes reused from the folder.
    pub reused: usize,
    /// Examples in the shard's CSV.
    pub examples: usize,
    /// The shard's CSV.
    pub file: PathBuf,
    /// SHA-256 of the shard's CSV.
    pub checksum: String,
    /// Wall seconds.
    pub wall_seconds: f64,
}

/// The schema file of the MPC dataset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PolicySchema {
    /// The policy format whose inputs the feature columns are.
    pub policy_format: String,
    /// Every column, "name: unit / meaning".
    pub columns: Vec<String>,
    /// The road generator's seed.
    pub seed: u64,
    /// Bumps and roads per criterion.
    pub counts: (usize, usize),
    /// The command that wrote it.
    pub command: String,
    /// The commit it was written at.
    pub commit: String,
    /// (file, examples, SHA-256) of every shard written so far, by file name.
    pub shards: Vec<(String, usize, String)>,
}

/// The default counts per criterion.
pub fn default_counts(quick: bool) -> EpisodeCounts {
    if quick {
        EpisodeCounts { bumps: 2, roads: 1 }
    } else {
        EpisodeCounts {
            bumps: 60,
            roads: 15,
        }
    }
}

/// The inputs key of an episode file (`driver`: the driving policy file's SHA-256).
fn episode_key(study: &ControlStudy, spec: &EpisodeSpec, set: &DesignSet, driver: &str) -> String {
    format!(
        "v{} {FORMAT} {INPUTS} inputs | {:?} | sampling={:?} | {:?} | {} | driver={driver}",
        env!("CARGO_PKG_VERSION"),
        spec,
        study.sampling,
        study.preview_controllers,
        set.key
    )
}

/// The column names of the CSV.
pub fn columns() -> Vec<String> {
    let mut c = vec![
        "episode".to_string(),
        "validation".to_string(),
        "criterion".to_string(),
        "time_s".to_string(),
    ];
    c.extend(input_names());
    c.push("stiffness_n_per_m".into());
    c.push("damping_ns_per_m".into());
    c
}

/// Runs this shard of the episodes into `opts.out`.
pub fn run_policy_dataset(opts: &PolicyDataOptions) -> Result<PolicyDataOutcome> {
    let wall = Instant::now();
    let study = ControlStudy::default_study(opts.quick)?;
    let counts = opts.counts.unwrap_or_else(|| default_counts(opts.quick));
    let criteria: Vec<CriterionKind> = [CriterionKind::Omega1, CriterionKind::Omega2].into();
    let all = episodes(opts.seed, counts, &criteria);
    let mine: Vec<&EpisodeSpec> = all
        .iter()
        .enumerate()
        .filter(|(i, _)| opts.shard.is_none_or(|s| s.contains(*i)))
        .map(|(_, e)| e)
        .collect();
    let mut cases: Vec<_> = mine.iter().map(|e| (e.design_case, e.criterion)).collect();
    cases.sort_by_key(|&(b, c)| (b, c.name()));
    cases.dedup();
    let sets: Vec<_> = cases
        .into_par_iter()
        .map(|(b, c)| Ok(((b, c), design_set(&study, b, c, &opts.out)?)))
        .collect::<Result<_>>()?;
    let set_of = |e: &EpisodeSpec| {
        &sets
            .iter()
            .find(|(c, _)| *c == (e.design_case, e.criterion))
            .expect("optimised above")
            .1
    };
    let (driver, driver_sum) = match &opts.driver {
        Some(p) => {
            let bytes = std::fs::read(p).map_err(StudyError::io("cannot read the driver", p))?;
            (Some(PolicyFile::read(p)?), sha256_hex(&bytes))
        }
        None => (None, "mpc".to_string()),
    };
    let key_of = |e: &EpisodeSpec| episode_key(&study, e, set_of(e), &driver_sum);
    let path = |e: &EpisodeSpec| opts.out.join("episodes").join(format!("{}.json", e.id));
    let stored =
        |e: &EpisodeSpec| read_stored_json::<Episode>(&path(e)).filter(|s| s.key == key_of(e));
    let todo: Vec<&&EpisodeSpec> = mine.iter().filter(|e| stored(e).is_none()).collect();
    let reused = mine.len() - todo.len();
    todo.par_iter()
        .map(|e| -> Result<()> {
            let key = key_of(e);
            let ep = run_episode(&study, e, set_of(e), driver.as_ref(), &key)
                .within(|| format!("episode {}", e.id))?;
            write_json_atomic(&path(e), &ep)?;
            eprintln!(
                "dataset: {} ({} samples, {:.1} CPU s)",
                e.id,
                ep.time.len(),
                ep.cpu_seconds
            );
            Ok(())
        })
        .collect::<Result<Vec<()>>>()?;
    // The shard's CSV from every stored episode, in list order.
    let mut csv = columns().join(",");
    csv.push('\n');
    let mut examples = 0;
    for e in &mine {
        let ep = stored(e).ok_or_else(|| {
            StudyError::Design(format!("episode {} is missing after its run", e.id))
        })?;
        for k in 0..ep.time.len() {
            write!(
                csv,
                "{},{},{},{}",
                e.id,
                u8::from(e.validation),
                e.criterion.name(),
                ep.time[k]
            )
            .expect("write to a String");
            for v in &ep.features[k][..INPUTS] {
                write!(csv, ",{v:e}").expect("write to a String");
            }
            writeln!(csv, ",{:e},{:e}", ep.stiffness[k], ep.damping[k]).expect("write");
        }
        examples += ep.time.len();
    }
    let shard = opts.shard.unwrap_or(Shard { index: 1, count: 1 });
    let name = format!("policy-shard-{}-of-{}.csv", shard.index, shard.count);
    let file = opts.out.join("dataset").join(&name);
    write_text_atomic(&file, &csv)?;
    let checksum = sha256_hex(csv.as_bytes());
    write_schema(opts, counts, (&name, examples, &checksum))?;
    Ok(PolicyDataOutcome {
        finished: todo.len(),
        reused,
        examples,
        file,
        checksum,
        wall_seconds: wall.elapsed().as_secs_f64(),
    })
}

/// Adds (or replaces) this shard's line in the schema file.
fn write_schema(
    opts: &PolicyDataOptions,
    counts: EpisodeCounts,
    (name, examples, checksum): (&str, usize, &str),
) -> Result<()> {
    let path = opts.out.join("dataset").join("policy-schema.json");
    let mut shards: Vec<(String, usize, String)> = read_stored_json::<PolicySchema>(&path)
        .filter(|s| s.seed == opts.seed && s.counts == (counts.bumps, counts.roads))
        .map(|s| s.shards)
        .unwrap_or_default();
    shards.retain(|(n, _, _)| n != name);
    shards.push((name.to_string(), examples, checksum.to_string()));
    shards.sort();
    let mut cols = vec![
        "episode: id of the episode (its road); the validation split is by episode".to_string(),
        "validation: 1 if the episode is held out of training".into(),
        "criterion: omega1 | omega2, the criterion the MPC's cost fits".into(),
        "time_s: s, the sample's time".into(),
    ];
    cols.extend(
        input_names()
            .into_iter()
            .map(|n| format!("{n}: a policy input (docs/policy.md#the-inputs)")),
    );
    cols.push("stiffness_n_per_m: N/m, the MPC's command".into());
    cols.push("damping_ns_per_m: N·s/m, the MPC's command".into());
    let args: Vec<String> = std::env::args().skip(1).collect();
    let schema = PolicySchema {
        policy_format: FORMAT.into(),
        columns: cols,
        seed: opts.seed,
        counts: (counts.bumps, counts.roads),
        command: format!("study {}", args.join(" ")),
        commit: commit(),
        shards,
    };
    write_json_atomic(&path, &schema)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_are_the_inputs_between_the_ids_and_the_commands() {
        let c = columns();
        assert_eq!(c.len(), 4 + INPUTS + 2);
        assert_eq!(c[4], "speed_m_per_s");
        assert_eq!(c.last().unwrap(), "damping_ns_per_m");
    }
}
