//! `study certify --quick` end to end on a small study
//! (docs/design.md#11-certified-optima-and-the-benchmark-protocol): case files and best-known.json
//! with their fields, f* no worse than any run, the nesting of d3 over d1, resuming, and a bad case
//! id refused by name.

use std::path::Path;
use std::process::{Command, Output};

use seatopt::study::certify::BestKnownFile;

const SMALL: &str = r#"
name = "small"
bumps = ["smooth"]
criteria = ["omega2"]
variables = ["d1", "d3"]
optimisers = ["scp"]
budget = 40
quick_budget = 6

[manoeuvre]
duration = 1.5
"#;

fn study(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_study"))
        .args(args)
        .output()
        .expect("run study")
}

fn ok(o: &Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "exit {:?}: {err}", o.status.code());
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn certify(file: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "certify",
        "--quick",
        "--study",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    study(&args)
}

#[test]
fn quick_certify_writes_best_known_with_nesting_and_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("small.toml");
    std::fs::write(&file, SMALL).unwrap();
    let out = dir.path().join("certify");
    let text = ok(&certify(&file, &out, &[]));
    assert!(text.contains("2 cases certified now"), "{text}");
    let bk: BestKnownFile =
        serde_json::from_str(&std::fs::read_to_string(out.join("best-known.json")).unwrap())
            .unwrap();
    assert_eq!(bk.cases.len(), 2);
    let (d1, d3) = (
        bk.case("smooth-omega2-d1").unwrap(),
        bk.case("smooth-omega2-d3").unwrap(),
    );
    assert_eq!((d1.x_star.len(), d3.x_star.len()), (15, 30));
    assert_eq!(d3.names.len(), 30);
    for c in [d1, d3] {
        assert_eq!(c.f_star, c.certificate.f);
        // Polishing only improves: f* is no worse than any run of the case.
        assert!(c.runs.iter().all(|r| c.f_star <= r.best), "{c:?}");
        let want = (c.omega_ref_reference - c.omega_ref) / c.omega_ref_reference * 100.0;
        assert!((c.delta_percent - want).abs() < 1e-12);
        assert!(c.runs.iter().any(|r| r.start == c.start));
        assert!(!c.commit.is_empty() && c.command.contains("certify"));
    }
    // Three starts (reference, lhs-1, the constant-seat grid's best) must all reach within
    // 0.5 % of f* to pass; otherwise d1 runs a further batch (lhs-2), then hops from its best
    // point (hop-1).
    let labels = |c: &seatopt::study::certify::BestKnown| -> Vec<String> {
        c.runs.iter().map(|r| r.start.clone()).collect()
    };
    let l1 = labels(d1);
    let first = ["reference", "lhs-1", "constant-grid"];
    assert_eq!(l1[..3], first, "{l1:?}");
    let further = &l1[3..];
    assert!(
        (further.is_empty() || further == ["lhs-2"]) && d1.certificate.starts.passed
            || further == ["lhs-2", "hop-1"],
        "{l1:?} {:?}",
        d1.certificate
    );
    // d3 starts from the grid's best constant seat, the embedded d1 optimum and the constant
    // seat's optimum (then the further batches while the starts check fails), and nests.
    let l3 = labels(d3);
    assert_eq!(
        l3[..5],
        [
            "reference",
            "lhs-1",
            "constant-grid",
            "d1-optimum",
            "constant-seat"
        ]
    );
    let rest: Vec<&str> = l3[5..].iter().map(String::as_str).collect();
    assert!(
        [vec![], vec!["lhs-2"], vec!["lhs-2", "hop-1"]].contains(&rest),
        "{l3:?}"
    );
    let seat = d3.runs.iter().find(|r| r.start == "constant-seat").unwrap();
    let grid3 = d3.runs.iter().find(|r| r.start == "constant-grid").unwrap();
    // The constant seat's Hooke–Jeeves starts at the grid's best, so it only improves on it.
    assert!(seat.start_value <= grid3.start_value + 1e-12 * grid3.start_value);
    let embedded = d3.runs.iter().find(|r| r.start == "d1-optimum").unwrap();
    assert!((embedded.start_value - d1.f_star).abs() <= 1e-12 * d1.f_star);
    assert_eq!(bk.nesting.len(), 1);
    assert!(bk.nesting[0].holds && bk.nesting[0].bound <= d1.f_star);

    // A rerun skips both cases and writes the same optimum.
    let again = ok(&certify(&file, &out, &[]));
    assert!(
        again.contains("0 cases certified now, 2 already done"),
        "{again}"
    );
    let bk2: BestKnownFile =
        serde_json::from_str(&std::fs::read_to_string(out.join("best-known.json")).unwrap())
            .unwrap();
    assert_eq!(bk2.cases, bk.cases);

    // Merge from the folder into another gives the same cases.
    let merged = dir.path().join("merged");
    let m = merged.join("best-known.json");
    ok(&certify(
        &file,
        &merged,
        &[
            "--merge",
            out.to_str().unwrap(),
            "--best-known",
            m.to_str().unwrap(),
        ],
    ));
    let bk3: BestKnownFile = serde_json::from_str(&std::fs::read_to_string(&m).unwrap()).unwrap();
    assert_eq!(bk3.cases, bk.cases);

    // A fresh certification that replaces a best-known file starts from its optima too
    // (after the constant-seat grid), at their stored values.
    let again_dir = dir.path().join("again");
    let replaced = dir.path().join("replaced.json");
    std::fs::copy(out.join("best-known.json"), &replaced).unwrap();
    ok(&certify(
        &file,
        &again_dir,
        &["--best-known", replaced.to_str().unwrap()],
    ));
    let bk4: BestKnownFile =
        serde_json::from_str(&std::fs::read_to_string(&replaced).unwrap()).unwrap();
    for (new, old) in bk4.cases.iter().zip(&bk.cases) {
        assert_eq!(labels(new)[3], "previous-best-known", "{:?}", labels(new));
        let prior = new.runs.iter().find(|r| r.start == "previous-best-known");
        let prior = prior.unwrap();
        assert!((prior.start_value - old.f_star).abs() <= 1e-12 * old.f_star);
        assert!(new.f_star <= old.f_star * (1.0 + 1e-12));
    }

    let bad = certify(&file, &out, &["--case", "smooth-omega9-d3"]);
    assert_eq!(bad.status.code(), Some(1));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("smooth-omega9-d3") && err.contains("smooth-omega2-d1"),
        "{err}"
    );
}
