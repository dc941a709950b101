//! The benchmark protocol in `compare-optimisers`
//! (docs/design.md#11-certified-optima-and-the-benchmark-protocol) on a small study with two starts
//! per case: the Latin-hypercube run files, benchmark.md/csv/json, the data profiles and gap
//! figures, and a stale f* reported and replaced by the better value.

use std::path::Path;
use std::process::Command;

use seatopt::optimise::certificate::{Certificate, Check};
use seatopt::study::certified::verdicts;
use seatopt::study::certify::{assemble, BestKnown};
use seatopt::study::runner::RunFile;

const SMALL: &str = r#"
name = "small"
bumps = ["smooth"]
criteria = ["omega2"]
variables = ["d1"]
optimisers = ["scp"]
starts = 2
quick_starts = 2
budget = 40
quick_budget = 6

[manoeuvre]
duration = 1.5
"#;

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// A case record with f* = `f_star` and Δ = `delta` (the certificate is not used).
fn case(id: &str, f_star: f64, delta: f64) -> BestKnown {
    let check = Check {
        value: 0.0,
        limit: 0.0,
        passed: true,
    };
    let certificate = Certificate {
        f: f_star,
        coordinate_moves: check.clone(),
        model_decrease: check.clone(),
        projected_gradient: None,
        starts: check,
        passed: true,
    };
    let parts: Vec<&str> = id.split('-').collect();
    BestKnown {
        case: id.into(),
        bump: parts[0].into(),
        criterion: parts[1].into(),
        variables: parts[2].parse().unwrap(),
        names: Vec::new(),
        f_star,
        x_star: Vec::new(),
        omega_ref: 0.0,
        omega_ref_reference: 0.0,
        delta_percent: delta,
        certificate,
        found_by: "test".into(),
        start: "reference".into(),
        runs: Vec::new(),
        command: String::new(),
        commit: String::new(),
        wall_seconds: 0.0,
        key: String::new(),
    }
}

/// A best-known file whose only case is smooth-omega2-d1 with f* = `f_star`.
fn best_known(path: &Path, f_star: f64) {
    let file = assemble(vec![case("smooth-omega2-d1", f_star, 0.0)], "test", "test");
    std::fs::write(path, serde_json::to_string(&file).unwrap()).unwrap();
}

#[test]
fn pattern_verdicts_come_from_the_certified_deltas() {
    // smooth: Ω1 Δ = 10, 20, 30 (d3 best), Ω2 Δ = 40, 50, 45 (d2 best); sharp all 5.
    let mut cases = Vec::new();
    for (bump, d) in [
        ("smooth", [[10.0, 20.0, 30.0], [40.0, 50.0, 45.0]]),
        ("sharp", [[5.0; 3]; 2]),
    ] {
        for (ci, criterion) in ["omega1", "omega2"].iter().enumerate() {
            for (vi, v) in ["d1", "d2", "d3"].iter().enumerate() {
                cases.push(case(&format!("{bump}-{criterion}-{v}"), 1.0, d[ci][vi]));
            }
        }
    }
    let text = verdicts(&assemble(cases, "t", "t"));
    assert!(
        text.contains(
            "smooth bump, omega1: Δ(d1, d2, d3) = 10.0, 20.0, 30.0 % — d3 best: **holds**"
        ),
        "{text}"
    );
    assert!(
        text.contains(
            "smooth bump, omega2: Δ(d1, d2, d3) = 40.0, 50.0, 45.0 % — d3 best: **does not hold**"
        ),
        "{text}"
    );
    // Means 20 and 45: Ω2 better on the smooth bump; equal (5, 5) on the sharp: not better.
    assert!(
        text.contains("smooth bump: mean Δ Ω1 20.0 %, Ω2 45.0 % — Ω2 better than Ω1: **holds**"),
        "{text}"
    );
    assert!(
        text.contains(
            "sharp bump: mean Δ Ω1 5.0 %, Ω2 5.0 % — Ω2 better than Ω1: **does not hold**"
        ),
        "{text}"
    );
    assert!(text.contains("Mean Δ smooth 32.5 %, sharp 5.0 % — larger improvement on the sharp bump: **does not hold**"), "{text}");
}

#[test]
fn compare_writes_the_benchmark_and_reports_a_stale_optimum() {
    let dir = tempfile::tempdir().unwrap();
    let study = dir.path().join("small.toml");
    std::fs::write(&study, SMALL).unwrap();
    let bk = dir.path().join("best-known.json");
    // Far above anything a run reaches: every run beats it, so it is stale.
    best_known(&bk, 1e3);
    let out = dir.path().join("results");
    let compare = || {
        Command::new(env!("CARGO_BIN_EXE_study"))
            .args(["compare-optimisers", "--quick", "--study"])
            .arg(&study)
            .arg("--out")
            .arg(&out)
            .arg("--figures")
            .arg(out.join("figures"))
            .arg("--best-known")
            .arg(&bk)
            .output()
            .unwrap()
    };
    let o = compare();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("f* for smooth-omega2-d1 is stale"), "{err}");

    let run = |id: &str| -> RunFile {
        serde_json::from_str(&read(&out.join("runs").join(format!("{id}.json")))).unwrap()
    };
    let (r0, r1) = (
        run("smooth-omega2-d1-scp"),
        run("smooth-omega2-d1-scp-lhs1"),
    );
    assert_eq!((r0.spec.start, r1.spec.start), (0, 1));
    assert_ne!(r0.record.criterion_start, r1.record.criterion_start);

    let md = read(&out.join("benchmark.md"));
    assert!(md.contains("is stale") && md.contains("lhs-1"), "{md}");
    let csv = read(&out.join("benchmark.csv"));
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 3, "{csv}");
    for (row, tau) in rows.iter().zip(["1e-1", "1e-2", "1e-3"]) {
        let f: Vec<&str> = row.split(',').collect();
        assert_eq!((f[0], f[1], f[2]), ("scp", tau, "2"), "{row}");
    }
    // f* became the best run's value: that run reached every target.
    assert!(
        rows.iter().all(|r| r.split(',').nth(3).unwrap() != "0"),
        "{csv}"
    );
    for fig in [
        "data_profile_cpu.svg",
        "data_profile_evaluations.svg",
        "gap_smooth_omega2.svg",
    ] {
        let svg = read(&out.join("figures").join(fig));
        assert!(svg.contains("scp"), "{fig}");
    }

    // An external optimiser's run files (the run-file format with a name the registry does
    // not know, as `python -m seatopt.external` writes them) join the benchmark on a rerun;
    // one with another study's key does not.
    let runs = out.join("runs");
    let mut ext: serde_json::Value =
        serde_json::from_str(&read(&runs.join("smooth-omega2-d1-scp-lhs1.json"))).unwrap();
    for (name, key) in [("scipy-test", None), ("scipy-other", Some("another study"))] {
        ext["id"] = format!("smooth-omega2-d1-{name}-lhs1").into();
        ext["spec"]["optimiser"] = name.into();
        ext["record"]["optimiser"] = name.into();
        if let Some(k) = key {
            ext["key"] = k.into();
        }
        std::fs::write(
            runs.join(format!("smooth-omega2-d1-{name}-lhs1.json")),
            ext.to_string(),
        )
        .unwrap();
    }
    let again = compare();
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    let csv = read(&out.join("benchmark.csv"));
    let external: Vec<Vec<&str>> = csv
        .lines()
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|f| f[0] == "scipy-test")
        .collect();
    assert_eq!(external.len(), 3, "{csv}");
    // One run (the copy of scp's lhs-1 run), and it reached every target as that run did.
    assert!(external.iter().all(|f| f[2] == "1" && f[3] != "0"), "{csv}");
    assert!(!csv.contains("scipy-other"), "{csv}");
    assert!(read(&out.join("benchmark.md")).contains("scipy-test"));
}
