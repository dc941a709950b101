//! The control study (docs/control.md#the-control-study) end to end on its quick section:
//! the issue's columns, the reference seat's row against an independent simulation, the
//! fractions at their anchors, resuming, sharding, a CSV road, and bad study files.

use std::path::Path;
use std::process::Command;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use seatopt::objective::Scoring;
use seatopt::simulation::integrator::TimeGrid;
use seatopt::simulation::manoeuvre::{Manoeuvre, ManoeuvreSettings};
use seatopt::simulation::road::BumpShape;
use seatopt::simulation::seat::SeatSchedule;
use seatopt::simulation::signals::col;
use seatopt::study::control::definition::{ControlStudy, DEFAULT_STUDY_TOML};
use seatopt::study::control::scenario::CsvRoad;
use seatopt::study::control::{run_control, ControlOptions, ControlOutcome};
use seatopt::study::definition::Shard;
use seatopt::study::robustness::scenario::scenario_model;

fn run(
    study: &ControlStudy,
    roads: &[CsvRoad],
    out: &Path,
    shard: Option<Shard>,
) -> ControlOutcome {
    run_control(&ControlOptions {
        study: study.clone(),
        roads: roads.to_vec(),
        out: out.to_path_buf(),
        shard,
        interrupt: Arc::new(AtomicBool::new(false)),
    })
    .unwrap()
}

/// The CSV's rows as maps from column to value.
fn rows(out: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let text = std::fs::read_to_string(out.join("control.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines
        .map(|l| {
            head.iter()
                .cloned()
                .zip(l.split(',').map(String::from))
                .collect()
        })
        .collect()
}

/// The CSV without the per-step times (the only columns a rerun may change).
fn without_times(out: &Path) -> Vec<Vec<String>> {
    rows(out)
        .into_iter()
        .map(|r| {
            let mut v: Vec<(String, String)> = r
                .into_iter()
                .filter(|(k, _)| !k.starts_with("step_"))
                .collect();
            v.sort();
            v.into_iter().map(|(k, x)| format!("{k}={x}")).collect()
        })
        .collect()
}

/// The smooth design case's own road (the bump 1 m ahead of the front tyres) as a CSV file.
fn write_csv_road(path: &Path) {
    let model = scenario_model(10.0, 80.0, 80.0).unwrap();
    let m =
        Manoeuvre::with_bump(&model, BumpShape::smooth(), &ManoeuvreSettings::default()).unwrap();
    let mut s = String::from("x,h\n");
    for (x, h) in m.road.xs().iter().zip(m.road.hs()) {
        s.push_str(&format!("{x},{h}\n"));
    }
    std::fs::write(path, s).unwrap();
}

#[test]
fn quick_study_columns_anchors_resume_shards_and_a_csv_road() {
    let study = ControlStudy::default_study(true).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let road = dir.path().join("bump_road.csv");
    write_csv_road(&road);
    let roads = [CsvRoad {
        path: road,
        speed_kmh: 10.0,
    }];
    let out = dir.path().join("control");
    // Two shards: the first leaves the tables to the run that finds every pair.
    let first = run(&study, &roads, &out, Some(Shard { index: 1, count: 2 }));
    assert!(first.missing > 0 && first.written.is_empty(), "{first:?}");
    assert!(!out.join("control.md").exists());
    let second = run(&study, &roads, &out, Some(Shard { index: 2, count: 2 }));
    assert_eq!(second.missing, 0, "{second:?}");
    assert!(out.join("control.md").exists() && out.join("figures/control_fraction.svg").exists());
    let pairs = first.finished + second.finished;
    // The quick study: the smooth design case, a random road and the CSV road, Ω1.
    assert_eq!(pairs, 3);

    let table = rows(&out);
    let columns = [
        "scenario",
        "criterion",
        "controller",
        "criterion_value",
        "delta_percent",
        "fraction_of_limit",
        "travel_mm",
        "end_stop_hit",
        "control_period_ms",
        "step_median_us",
        "step_p99_us",
        "step_max_us",
    ];
    for c in columns {
        assert!(table[0].contains_key(c), "column {c}");
    }
    let find = |scenario: &str, controller: &str| {
        table
            .iter()
            .find(|r| r["scenario"] == scenario && r["controller"] == controller)
            .unwrap_or_else(|| panic!("{scenario} {controller}"))
    };
    let value = |r: &std::collections::HashMap<String, String>, c: &str| -> f64 {
        r[c].parse().unwrap_or_else(|_| panic!("{c} = '{}'", r[c]))
    };
    // Every bump and CSV-road scenario has its limit at fraction 1, the reference at 0; the
    // random road has no limit and no fraction.
    for scenario in ["smooth-speed-10", "csv-bump_road-10"] {
        assert_eq!(value(find(scenario, "limit"), "fraction_of_limit"), 1.0);
        assert_eq!(value(find(scenario, "reference"), "fraction_of_limit"), 0.0);
        let limit = find(scenario, "limit");
        assert!(
            value(limit, "travel_mm") <= 75.0 + 0.5,
            "the admissible limit's travel"
        );
        assert_eq!(limit["end_stop_hit"], "false");
    }
    assert!(table
        .iter()
        .all(|r| r["scenario"] != "road-B-40" || r["controller"] != "limit"));
    assert_eq!(find("road-B-40", "skyhook")["fraction_of_limit"], "");
    // Each controller's own compute was measured in the run.
    for r in table.iter().filter(|r| r["controller"] != "limit") {
        assert!(value(r, "step_max_us") > 0.0 && value(r, "control_period_ms") == 5.0);
        assert!(value(r, "step_median_us") <= value(r, "step_p99_us"));
    }

    // The CSV road is the design case's road: every controller (and the limit) scores the
    // same there.
    for r in table.iter().filter(|r| r["scenario"] == "csv-bump_road-10") {
        let bump = find("smooth-speed-10", &r["controller"]);
        let (a, b) = (value(r, "criterion_value"), value(bump, "criterion_value"));
        assert!(
            (a - b).abs() <= 1e-9 * b,
            "{}: {a} against {b}",
            r["controller"]
        );
    }
    assert!(table
        .iter()
        .all(|r| r["scenario"] != "csv-bump_road-10" || r["controller"] != "time-schedule"));

    // The reference seat's row against an independent simulation: the constant seat applied
    // directly (no controller) on the controlled run's grid (T_c / 2 = 2.5 ms).
    let model = scenario_model(10.0, 80.0, 80.0).unwrap();
    let settings = ManoeuvreSettings {
        step: 0.0025,
        ..ManoeuvreSettings::default()
    };
    let m = Manoeuvre::with_bump(&model, BumpShape::smooth(), &settings).unwrap();
    let a = m
        .simulate(&SeatSchedule::constant(90_000.0, 1_500.0))
        .unwrap()
        .signals
        .column(col::SEAT_ACC);
    let grid = TimeGrid {
        step: 0.0025,
        steps: a.len() - 1,
    };
    let omega1 = Scoring::paper(&grid).metrics(&a).omega1;
    let reported = value(find("smooth-speed-10", "reference"), "criterion_value");
    assert!(
        (reported - omega1).abs() <= 1e-9 * omega1,
        "reference Ω1 {reported} against {omega1}"
    );

    // A rerun reuses everything; removing one run file reruns that pair alone (its limit
    // kept), to the same table (the per-step times aside).
    let before = without_times(&out);
    let again = run(&study, &roads, &out, None);
    assert_eq!((again.finished, again.reused, again.missing), (0, 3, 0));
    std::fs::remove_file(out.join("runs/road-B-40_omega1.json")).unwrap();
    let redo = run(&study, &roads, &out, None);
    assert_eq!((redo.finished, redo.reused), (1, 2));
    assert_eq!(without_times(&out), before);
}

#[test]
fn bad_study_files_and_options_fail_with_the_file_field_and_value() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, DEFAULT_STUDY_TOML.replacen("\"mpc\"", "\"mcp\"", 1)).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_study"))
        .args(["control", "--study"])
        .arg(&bad)
        .args(["--out"])
        .arg(dir.path().join("o"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("bad.toml") && err.contains("controllers[9]") && err.contains("'mcp'"),
        "{err}"
    );
    let out = Command::new(env!("CARGO_BIN_EXE_study"))
        .args([
            "control", "--quick", "--road", "x.csv", "--speed", "-3", "--out",
        ])
        .arg(dir.path().join("o"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("--speed -3"), "{err}");
}

#[test]
fn a_bad_policy_file_stops_the_study_before_any_work_and_names_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("policy.json");
    std::fs::write(&bad, r#"{"format": "seatopt-policy-1"}"#).unwrap();
    let mut study = ControlStudy::default_study(true).unwrap();
    study.policy_file = bad.clone();
    let out = dir.path().join("out");
    let e = run_control(&ControlOptions {
        study,
        roads: Vec::new(),
        out: out.clone(),
        shard: None,
        interrupt: Arc::new(AtomicBool::new(false)),
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("policy.json"), "{e}");
    assert!(!out.join("designs").exists(), "no design was optimised");
}
