//! The study end to end (docs/design.md#10-outputs, #14-python-and-cluster-runs): the quick paper
//! study through the CLI, its files and their contents; resuming, shards + merge and an interrupted
//! run all give the same tables.csv as one uninterrupted run.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use common::{ok, study};
use seatopt::optimise::OptimiserKind;
use seatopt::study::definition::{Shard, StudyDefinition};

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn the_default_study_has_the_papers_twelve_cases_times_five_optimisers() {
    let default = StudyDefinition::default_study();
    assert_eq!(default.cases().len(), 12);
    // One start (the reference seat), so that the budget carries every run to its own rule.
    assert_eq!(default.runs().len(), 60);
    assert!(default.runs().iter().all(|r| r.start == 0));
    // With 3 starts: the reference and two Latin-hypercube points per case and optimiser.
    let def = StudyDefinition {
        starts: 3,
        ..default
    };
    let runs = def.runs();
    assert_eq!(runs.len(), 180);
    assert_eq!(runs[0].id(), "smooth-omega1-d1-hooke-jeeves");
    assert_eq!(runs[1].id(), "smooth-omega1-d1-hooke-jeeves-lhs1");
    assert_eq!(runs[179].id(), "sharp-omega2-d3-multi-fidelity-lhs2");
    // --quick runs from the reference only: one run per case and optimiser.
    let quick = def.for_quick(true).runs();
    assert_eq!(quick.len(), 60);
    assert!(quick.iter().all(|r| r.start == 0));
    // Shards partition the runs: every run in exactly one of 5 slices.
    let shards: Vec<Shard> = (1..=5).map(|k| format!("{k}/5").parse().unwrap()).collect();
    for i in 0..runs.len() {
        assert_eq!(shards.iter().filter(|s| s.contains(i)).count(), 1);
    }
    assert!(
        "0/3".parse::<Shard>().is_err()
            && "4/3".parse::<Shard>().is_err()
            && "x".parse::<Shard>().is_err()
    );
}

#[test]
fn the_quick_paper_study_writes_tables_and_figures_that_agree_with_evaluate() {
    let dir = tempfile::tempdir().unwrap();
    // Without --figures, a run into another folder puts its figures under it.
    let out = dir.path().join("results");
    let figs = out.join("figures");
    let text = ok(&study(&[
        "compare-optimisers",
        "--quick",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(text.contains("60 finished now"), "{text}");
    // The closing summary: one best Δ per case (12), the wall time and the paths.
    let summary = text.split("best Δ per case:").nth(1).expect("summary");
    assert_eq!(
        summary
            .lines()
            .filter(|l| l.trim_end().ends_with(')'))
            .count(),
        12,
        "{text}"
    );
    assert!(
        summary.contains("sharp-omega2-d3") && text.contains("wall time"),
        "{text}"
    );
    assert!(
        text.contains(&format!("figures in {}", figs.display())),
        "{text}"
    );
    let csv = read(&out.join("tables.csv"));
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 60);
    for r in &rows {
        let (before, after, delta): (f64, f64, f64) = (
            r[4].parse().unwrap(),
            r[5].parse().unwrap(),
            r[6].parse().unwrap(),
        );
        // Ω_ref may rise when another criterion is minimised; the minimised one never does.
        assert!(
            (delta - (before - after) / before * 100.0).abs() < 1e-3,
            "{r:?}"
        );
        let (c0, c1): (f64, f64) = (r[7].parse().unwrap(), r[8].parse().unwrap());
        assert!(c1 <= c0 + 1e-12, "{r:?}");
    }
    // The reference Ω_ref in the tables is the one `study evaluate` computes independently.
    let eval = ok(&study(&["evaluate", "--bump", "sharp", "--json"]));
    let json: serde_json::Value = serde_json::from_str(&eval).unwrap();
    let reference = json["omega_ref"].as_f64().unwrap();
    let sharp_before: f64 = rows.iter().find(|r| r[0] == "sharp").unwrap()[4]
        .parse()
        .unwrap();
    assert!(
        (sharp_before - reference).abs() < 1e-5 * reference,
        "{sharp_before} vs {reference}"
    );
    let md = read(&out.join("tables.md"));
    for needle in [
        "Table 1 — smooth bump",
        "Table 2 — sharp bump",
        "13.94",
        "153.97",
        "84.00",
        "Optimiser comparison",
        "d3 best",
        "isolation frequency",
    ] {
        assert!(md.contains(needle), "tables.md lacks '{needle}'");
    }
    // The tables at f* have one column per optimiser (each listed once, however many cases).
    let header = md
        .lines()
        .find(|l| l.starts_with("| objective function | Ω_ref at x*"))
        .expect("the tables at f*");
    for o in ["hooke-jeeves", "scp", "multi-fidelity"] {
        let cell = format!("| Δ % {o} |");
        assert_eq!(header.matches(&cell).count(), 1, "{header}");
    }
    let results: serde_json::Value =
        serde_json::from_str(&read(&out.join("results.json"))).unwrap();
    assert_eq!(results["runs"].as_array().unwrap().len(), 60);
    assert_eq!(results["version"], env!("CARGO_PKG_VERSION"));
    for name in [
        "decision_variables_sharp.svg",
        "seat_acceleration_smooth.svg",
        "criteria_sharp.svg",
        "convergence_sharp_omega2.svg",
        "cabin_spectrum_smooth.svg",
    ] {
        let svg = read(&figs.join(name));
        assert!(
            svg.contains("time t [s]")
                || svg.contains("CPU time [s]")
                || svg.contains("frequency f [Hz]"),
            "{name} has no axis label"
        );
    }
    // A rerun into the same folder skips every run and rewrites identical tables.
    let again = ok(&study(&[
        "compare-optimisers",
        "--quick",
        "--out",
        out.to_str().unwrap(),
        "--resume",
    ]));
    assert!(again.contains("0 finished now, 60 already done"), "{again}");
    assert_eq!(read(&out.join("tables.csv")), csv);
    // The invocation that computed the runs is logged once (commit, runs, wall time), so a
    // report rebuilt later can say what they cost; the rerun computed nothing and adds none.
    let log: Vec<seatopt::study::commands::compare::Invocation> =
        serde_json::from_str(&read(&out.join("invocations.json"))).unwrap();
    assert_eq!(log.len(), 1, "{log:?}");
    assert_eq!((log[0].computed, log[0].reused), (60, 0));
    assert!(log[0].wall_seconds > 0.0 && !log[0].commit.is_empty());
}

const SMALL_STUDY: &str = r#"
name = "small"
bumps = ["smooth"]
criteria = ["omega2"]
variables = ["d1", "d3"]
optimisers = ["hooke-jeeves", "scp"]
budget = 40
quick_budget = 5
"#;

fn small_study(dir: &Path) -> PathBuf {
    let p = dir.join("small.toml");
    std::fs::write(&p, SMALL_STUDY).unwrap();
    p
}

fn run_small(study_file: &Path, out: &Path, extra: &[&str]) -> String {
    let mut args = vec![
        "compare-optimisers",
        "--study",
        study_file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--figures",
    ];
    let figs = out.join("figures");
    args.push(figs.to_str().unwrap());
    args.extend_from_slice(extra);
    ok(&study(&args))
}

#[test]
fn shards_merged_and_an_interrupted_run_resumed_give_the_same_tables() {
    let dir = tempfile::tempdir().unwrap();
    let file = small_study(dir.path());
    let single = dir.path().join("single");
    run_small(&file, &single, &[]);
    let reference = read(&single.join("tables.csv"));
    assert_eq!(reference.lines().count(), 5);

    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    assert!(run_small(&file, &a, &["--shard", "1/2"]).contains("shard done"));
    run_small(&file, &b, &["--shard", "2/2"]);
    let merged = dir.path().join("merged");
    let m = merged.to_str().unwrap();
    let merge = || {
        ok(&study(&[
            "merge",
            a.to_str().unwrap(),
            b.to_str().unwrap(),
            "--study",
            file.to_str().unwrap(),
            "--out",
            m,
            "--figures",
            &format!("{m}/figures"),
        ]))
    };
    merge();
    assert_eq!(read(&merged.join("tables.csv")), reference);
    // The merged report is the unsharded one: the benchmark against best-known.json too
    // (the same runs, cases and optimisers; the CPU times differ between computations),
    // and the shards' invocations are logged.
    let rows = |d: &Path| -> Vec<String> {
        read(&d.join("benchmark.csv"))
            .lines()
            .map(|l| l.split(',').take(5).collect::<Vec<_>>().join(","))
            .collect()
    };
    assert!(rows(&single).len() > 1);
    assert_eq!(rows(&merged), rows(&single));
    assert!(merged.join("benchmark.md").exists());
    let log: Vec<seatopt::study::commands::compare::Invocation> =
        serde_json::from_str(&read(&merged.join("invocations.json"))).unwrap();
    assert_eq!(log.iter().map(|i| i.computed).sum::<usize>(), 4, "{log:?}");
    merge(); // again: each shard's invocation is still logged once
    let again: Vec<seatopt::study::commands::compare::Invocation> =
        serde_json::from_str(&read(&merged.join("invocations.json"))).unwrap();
    assert_eq!(again, log);

    // Interrupt a run with SIGINT while its optimisations are going, then rerun.
    let broken = dir.path().join("broken");
    let mut child = Command::new(env!("CARGO_BIN_EXE_study"))
        .args([
            "compare-optimisers",
            "--study",
            file.to_str().unwrap(),
            "--out",
            broken.to_str().unwrap(),
            "--figures",
            broken.join("figures").to_str().unwrap(),
        ])
        .spawn()
        .unwrap();
    let count_runs = |d: &Path| -> usize {
        std::fs::read_dir(d.join("runs")).map_or(0, |it| {
            it.filter(|e| {
                !e.as_ref()
                    .unwrap()
                    .file_name()
                    .to_string_lossy()
                    .starts_with("reference")
            })
            .count()
        })
    };
    // Interrupt as soon as the first run has been written, while the others are running.
    let t0 = Instant::now();
    while count_runs(&broken) == 0 && t0.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(10));
    }
    Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    let status = child.wait().unwrap();
    let written = count_runs(&broken);
    if status.code() == Some(130) {
        assert!(
            (1..4).contains(&written),
            "{written} runs written before the interrupt"
        );
        assert!(!broken.join("tables.csv").exists());
    }
    let resumed = run_small(&file, &broken, &["--resume"]);
    assert!(
        resumed.contains(&format!("{} already done", written)),
        "{resumed}"
    );
    assert_eq!(read(&broken.join("tables.csv")), reference);
}

#[test]
fn the_committed_study_files_load_and_agree_with_the_built_in_study() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies");
    let paper = StudyDefinition::from_file(&dir.join("paper.toml")).unwrap();
    let builtin = StudyDefinition::default_study();
    assert_eq!(paper.runs(), builtin.runs());
    assert_eq!((paper.starts, paper.quick_starts), (1, 1));
    // Hooke–Jeeves to its own step rule: the paper's cases, the paper's method alone, and a
    // budget that is only a safety net.
    let hj = StudyDefinition::from_file(&dir.join("hooke-jeeves-converged.toml")).unwrap();
    assert_eq!(hj.cases(), builtin.cases());
    let names: Vec<&str> = hj.optimisers.iter().map(|o| o.name()).collect();
    assert_eq!(names, ["hooke-jeeves"]);
    assert!(hj.budget >= 10_000.0 && hj.manoeuvre == builtin.manoeuvre);
}

#[test]
fn a_studys_optimiser_settings_reach_the_method_and_bad_ones_name_their_field() {
    let default = StudyDefinition::default_study();
    let nm = OptimiserKind::named("nelder-mead").unwrap();
    assert_eq!(default.settings_of(nm)["relative_sd_tolerance"], 1e-6);
    // A method the study sets nothing for takes its documented defaults.
    let hj = OptimiserKind::named("hooke-jeeves").unwrap();
    assert!(default.settings_of(hj).is_empty());
    let base =
        "name = \"s\"\nbumps = [\"smooth\"]\ncriteria = [\"omega1\"]\nvariables = [\"d1\"]\n\
                optimisers = [\"nelder-mead\"]\nbudget = 10\nquick_budget = 5\n";
    let unknown = format!("{base}[optimiser_settings.simplex]\nmax_restarts = 1\n");
    let e = StudyDefinition::from_toml(&unknown, "bad.toml", None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("bad.toml") && e.contains("optimiser_settings.simplex"),
        "{e}"
    );
    let negative = format!("{base}[optimiser_settings.nelder-mead]\nrelative_sd_tolerance = -1\n");
    let e = StudyDefinition::from_toml(&negative, "bad.toml", None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("optimiser_settings.nelder-mead") && e.contains("relative_sd_tolerance"),
        "{e}"
    );
    let misspelt = format!("{base}[optimiser_settings.nelder-mead]\nsd_tolerance = 1e-6\n");
    let e = StudyDefinition::from_toml(&misspelt, "bad.toml", None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("sd_tolerance"), "{e}");
}
