//! The robustness study (docs/design.md#13-robustness-and-real-time-alternatives): semi-active laws
//! against their passive seat, the quick study end to end with its sanity relations, resuming and
//! sharding, and bad study files.

use std::process::Command;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use seatopt::model::Model;
use seatopt::simulation::manoeuvre::{Manoeuvre, ManoeuvreSettings};
use seatopt::simulation::road::BumpShape;
use seatopt::simulation::seat::{SeatSchedule, SemiActiveDamping};
use seatopt::simulation::signals::col;
use seatopt::study::definition::Shard;
use seatopt::study::robustness::definition::{Design, RobustnessStudy, DEFAULT_STUDY_TOML};
use seatopt::study::robustness::scenario::{Group, ScenarioResult};
use seatopt::study::robustness::{run_robustness, RobustnessOptions};

#[test]
fn semi_active_laws_with_zero_gain_are_the_passive_seat() {
    let model = Model::default_vehicle();
    let settings = ManoeuvreSettings {
        duration: 1.2,
        ..ManoeuvreSettings::default()
    };
    let m = Manoeuvre::with_bump(&model, BumpShape::smooth(), &settings).unwrap();
    let passive = SeatSchedule::constant(62_000.0, 2_700.0);
    let base = m.simulate(&passive).unwrap().signals;
    let law = |sky_gain, ground_gain| SemiActiveDamping {
        sky_gain,
        ground_gain,
        bounds: (10.0, 4000.0),
    };
    // Skyhook, groundhook and hybrid at zero gain: the same signals, bit for bit.
    let zero = m
        .simulate(&passive.clone().with_semi_active(law(0.0, 0.0)))
        .unwrap();
    assert_eq!(zero.signals.data, base.data);
    // A non-zero gain changes the seat's motion (the law is in the loop) ...
    let sky = m
        .simulate(&passive.clone().with_semi_active(law(3000.0, 0.0)))
        .unwrap();
    let ground = m
        .simulate(&passive.clone().with_semi_active(law(0.0, 3000.0)))
        .unwrap();
    let a0 = base.column(col::SEAT_ACC);
    for run in [&sky, &ground] {
        let a = run.signals.column(col::SEAT_ACC);
        let diff = a
            .iter()
            .zip(&a0)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(
            diff > 0.05,
            "largest change of the seat acceleration {diff} m/s²"
        );
    }
}

fn quick_study() -> RobustnessStudy {
    RobustnessStudy::default_study(true).unwrap()
}

fn run(
    study: &RobustnessStudy,
    out: &std::path::Path,
    shard: Option<Shard>,
) -> (usize, usize, usize) {
    let o = run_robustness(&RobustnessOptions {
        study: study.clone(),
        out: out.to_path_buf(),
        shard,
        interrupt: Arc::new(AtomicBool::new(false)),
    })
    .unwrap();
    (o.finished, o.skipped, o.missing)
}

#[test]
fn quick_study_sanity_resume_and_shards() {
    let study = quick_study();
    let dir = tempfile::tempdir().unwrap();
    let (finished, skipped, missing) = run(&study, dir.path(), None);
    assert_eq!((skipped, missing), (0, 0));
    assert!(finished >= 5);
    for f in [
        "robustness.md",
        "robustness.csv",
        "robustness.json",
        "figures/robustness_speed.svg",
    ] {
        assert!(dir.path().join(f).exists(), "{f} missing");
    }
    let csv = std::fs::read_to_string(dir.path().join("robustness.csv")).unwrap();

    // Sanity at the design case (smooth bump at the design speed), re-simulated here from the
    // stored designs: time schedule ≤ passive ≤ reference on their criterion (Ω_ref), the
    // semi-active laws ≤ the passive seat they start from, and the distance schedule equal
    // to the time schedule.
    let text = std::fs::read_to_string(dir.path().join("scenarios/smooth-speed-10.json")).unwrap();
    let r: ScenarioResult = serde_json::from_str(&text).unwrap();
    assert_eq!(r.scenario.group, Group::Speed);
    let value = |d: Design| {
        r.outcomes
            .iter()
            .find(|o| o.design == d)
            .unwrap()
            .metrics
            .omega_ref
    };
    let tol = 1e-9 * value(Design::Reference);
    assert!(value(Design::TimeSchedule) <= value(Design::Passive) + tol);
    assert!(value(Design::Passive) < value(Design::Reference));
    for d in [Design::Skyhook, Design::Groundhook, Design::Hybrid] {
        assert!(value(d) <= value(Design::Passive) + tol, "{d}");
    }
    assert!((value(Design::DistanceSchedule) - value(Design::TimeSchedule)).abs() < tol);
    // Off the design speed the distance schedule is a different seat.
    let text = std::fs::read_to_string(dir.path().join("scenarios/smooth-speed-15.json")).unwrap();
    let r15: ScenarioResult = serde_json::from_str(&text).unwrap();
    let v15 = |d: Design| {
        r15.outcomes
            .iter()
            .find(|o| o.design == d)
            .unwrap()
            .metrics
            .a_w
    };
    assert_ne!(v15(Design::DistanceSchedule), v15(Design::TimeSchedule));
    // The random road runs the causal designs only.
    let text = std::fs::read_to_string(dir.path().join("scenarios/road-B-40.json")).unwrap();
    let road: ScenarioResult = serde_json::from_str(&text).unwrap();
    assert!(road.outcomes.iter().all(|o| !o.design.needs_bump()));
    assert!(road.outcomes.iter().all(|o| o.metrics.a_w > 0.0));

    // A rerun reuses every file and writes the same table.
    assert_eq!(run(&study, dir.path(), None), (0, finished, 0));
    assert_eq!(
        std::fs::read_to_string(dir.path().join("robustness.csv")).unwrap(),
        csv
    );

    // Two shards into one folder: the first leaves scenarios missing (no tables), the
    // second completes them and writes the same table as the single run.
    let sharded = tempfile::tempdir().unwrap();
    let (f1, _, m1) = run(&study, sharded.path(), Some("1/2".parse().unwrap()));
    assert!(f1 > 0 && m1 > 0);
    assert!(!sharded.path().join("robustness.csv").exists());
    let (f2, _, m2) = run(&study, sharded.path(), Some("2/2".parse().unwrap()));
    assert_eq!((f1 + f2, m2), (finished, 0));
    assert_eq!(
        std::fs::read_to_string(sharded.path().join("robustness.csv")).unwrap(),
        csv
    );
}

#[test]
fn bad_study_files_get_a_named_error_and_exit_code_1() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "\"hybrid\"]",
            "\"hybird\"]",
            "field 'designs[6]' = 'hybird': unknown design",
        ),
        (
            "speeds_kmh = [5.0",
            "speeds_kmh = [-5.0",
            "field 'scenarios.speeds_kmh[0]' = -5",
        ),
        (
            "road_classes = [\"A\"",
            "road_classes = [\"E\"",
            "field 'scenarios.road_classes[0]' = 'E'",
        ),
    ];
    for (i, (from, to, want)) in cases.iter().enumerate() {
        assert!(DEFAULT_STUDY_TOML.contains(from), "{from}");
        let path = dir.path().join(format!("bad{i}.toml"));
        std::fs::write(&path, DEFAULT_STUDY_TOML.replacen(from, to, 1)).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_study"))
            .args(["robustness", "--study"])
            .arg(&path)
            .arg("--out")
            .arg(dir.path().join("out"))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{stderr}");
        assert!(
            stderr.contains(&path.display().to_string()) && stderr.contains(want),
            "{stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}

#[test]
fn quick_dataset_is_a_csv_described_by_its_schema() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_study"))
        .args(["dataset", "--quick", "--shard", "1/1", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let schema: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("dataset/schema.json")).unwrap(),
    )
    .unwrap();
    let names: Vec<&str> = schema["columns"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    let mut reader = csv::Reader::from_path(dir.path().join("dataset/shard-1-of-1.csv")).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(header, names);
    let rows: Vec<csv::StringRecord> = reader.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 2);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    for row in &rows {
        let num = |name: &str| row[col(name)].parse::<f64>().unwrap();
        // The smooth and sharp 6 cm, 0.5 m bumps: leading edge 1 m ahead of the front
        // contact, so the road is flat before and at its top at s = 1.25 m.
        assert_eq!(num("road_h_000"), 0.0);
        assert!((num("road_h_025") - 0.06).abs() < 1e-12);
        assert_eq!(num("road_h_120"), 0.0);
        // Node i at t_i = (i + 1)·t_e/15 lies v·t_i − 1 m past the leading edge.
        let v = num("speed_kmh") / 3.6;
        let (s0, s14) = (num("node_s_00"), num("node_s_14"));
        assert!(((s14 + 1.0) / (s0 + 1.0) - 15.0).abs() < 1e-9 && s0 + 1.0 > 0.0);
        assert!(v > 0.0 && num("omega_ref_optimised") <= num("omega_ref_reference"));
    }
}
