//! The `study` binary end to end (docs/design.md#10-outputs): `model --summary`, `--urdf`,
//! `--dynamics` against the library, bad input reported without a panic (exit 1, the file, field
//! and value named once).

mod common;

use std::process::Output;

use common::{stderr, stdout, study};

use seatopt::model::Model;
use seatopt::simulation::{recursive, trace, Workspace};

/// A failure with exit code 1, an `error:` message containing `parts`, and no panic.
fn assert_fails_cleanly(o: &Output, parts: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "stderr: {err}");
    assert!(err.starts_with("error: "), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    for p in parts {
        assert!(err.contains(p), "'{p}' missing from: {err}");
    }
}

/// A representative state: frame raised and pitched, cabin and seat displaced.
const Q: [f64; 20] = [
    0.5, 0.01, 0.41, 0.02, -0.03, 0.015, 0.002, -0.02, 0.01, 0.0, 0.0, 1.2, 1.3, -0.001, -0.03,
    0.005, 2.1, 2.2, 0.02, -0.01,
];
const QD: [f64; 20] = [
    2.78, 0.05, 0.1, 0.01, 0.2, -0.1, 0.02, 0.3, 0.1, 0.0, 0.0, 5.3, 5.4, 0.01, -0.2, 0.05, 5.35,
    5.36, -0.1, 0.4,
];

fn csv(v: &[f64]) -> String {
    v.iter().map(f64::to_string).collect::<Vec<_>>().join(",")
}

#[test]
fn help_lists_every_subcommand() {
    let o = study(&["--help"]);
    assert!(o.status.success());
    let text = stdout(&o);
    for cmd in [
        "model",
        "simulate",
        "evaluate",
        "optimise",
        "compare-optimisers",
        "merge",
    ] {
        assert!(text.contains(&format!("  {cmd} ")), "{cmd} missing: {text}");
    }
}

#[test]
fn summary_shows_the_design_figures() {
    let o = study(&["model", "--summary"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    for part in [
        "total mass        11845.0 kg",
        "sprung mass       9355.0 kg",
        "2.109 m behind the front axle, 1.065 m above the wheel centres",
        "fire_body",
        "theta11",
    ] {
        assert!(text.contains(part), "'{part}' missing from:\n{text}");
    }
}

#[test]
fn summary_json_parses() {
    let o = study(&["model", "--summary", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["bodies"].as_array().unwrap().len(), 13);
    assert_eq!(v["coordinates"][19]["name"], "z3");
    let sprung = v["sprung"]["mass"].as_f64().unwrap();
    assert!((sprung - 9355.0).abs() < 1e-6);
}

#[test]
fn urdf_is_written_with_one_joint_per_coordinate() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("truck.urdf");
    let o = study(&["model", "--urdf", path.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.starts_with("<?xml"));
    assert_eq!(text.matches("<joint ").count(), 20);
    assert_eq!(text.matches("</joint>").count(), 20);
    assert!(text.contains("<joint name=\"z3\" type=\"prismatic\">"));
    assert!(text.trim_end().ends_with("</robot>"));
}

fn dynamics_output(args: &[&str]) -> (Vec<Vec<f64>>, Vec<f64>, Vec<String>) {
    let o = study(args);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let a: Vec<Vec<f64>> = serde_json::from_value(v["mass_matrix"].clone()).unwrap();
    let bias: Vec<f64> = serde_json::from_value(v["bias"].clone()).unwrap();
    let names: Vec<String> = serde_json::from_value(v["coordinates"].clone()).unwrap();
    (a, bias, names)
}

#[test]
fn dynamics_matches_the_library() {
    let model = Model::default_vehicle();
    let mut ws = Workspace::new(&model);
    recursive::dynamics(&model, &mut ws, &Q, &QD);
    let (q, qd) = (csv(&Q), csv(&QD));
    let (a, bias, names) = dynamics_output(&["model", "--dynamics", "--q", &q, "--qd", &qd]);
    assert_eq!(names, model.coordinates);
    assert_eq!(a.len(), 20);
    // JSON carries shortest round-trip decimals; allow for an ulp in the parser.
    let (scale_a, scale_b) = (ws.mass_matrix.amax(), ws.bias.amax());
    for (i, row) in a.iter().enumerate() {
        assert_eq!(row.len(), 20);
        for (j, &x) in row.iter().enumerate() {
            let e = ws.mass_matrix[(i, j)];
            assert!((x - e).abs() <= 1e-15 * scale_a, "A[{i}][{j}]: {x} vs {e}");
        }
        assert!((bias[i] - ws.bias[i]).abs() <= 1e-15 * scale_b, "bias[{i}]");
    }
    // The trace formulation gives the same within round-off, and q̇ = 0 drops the
    // velocity terms.
    let (a_t, b_t) = trace::trace_dynamics(&model, &Q, &[0.0; 20]);
    let args = ["model", "--dynamics", "--q", &q, "--formulation", "trace"];
    let (a2, bias2, _) = dynamics_output(&args);
    for i in 0..20 {
        assert!((bias2[i] - b_t[i]).abs() <= 1e-12 * b_t.amax().max(1.0));
        for j in 0..20 {
            assert!((a2[i][j] - a_t[(i, j)]).abs() <= 1e-12 * a_t.amax());
        }
    }
    assert!((bias2[2] - bias[2]).abs() > 1e-3, "q̇ must change the bias");
}

#[test]
fn negative_leading_values_are_accepted() {
    let mut q = [0.0; 20];
    q[0] = -1.5;
    let (_, bias, _) = dynamics_output(&["model", "--dynamics", "--q", &csv(&q)]);
    assert_eq!(bias.len(), 20);
}

#[test]
fn bad_vectors_are_reported_without_a_panic() {
    let o = study(&["model", "--dynamics", "--q", "0,0,0"]);
    assert_fails_cleanly(&o, &["--q", "expected 20", "got 3"]);
    let mut tokens = vec!["0"; 20];
    tokens[4] = "0.1x";
    let q = tokens.join(",");
    let o = study(&["model", "--dynamics", "--q", &q]);
    assert_fails_cleanly(&o, &["--q", "'0.1x'", "theta1", "20"]);
    let zeros = vec!["0"; 20].join(",");
    let o = study(&["model", "--dynamics", "--q", &zeros, "--qd", "1,nan"]);
    assert_fails_cleanly(&o, &["--qd", "expected 20", "got 2"]);
    let mut tokens = vec!["0"; 20];
    tokens[19] = "inf";
    let o = study(&[
        "model",
        "--dynamics",
        "--q",
        &zeros,
        "--qd",
        &tokens.join(","),
    ]);
    assert_fails_cleanly(&o, &["--qd", "'inf'", "z3"]);
}

#[test]
fn a_bad_vehicle_file_is_reported_with_file_body_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("negative-mass.toml");
    let text = seatopt::model::DEFAULT_VEHICLE_TOML.replacen("mass = 650.0", "mass = -650.0", 1);
    assert_ne!(text, seatopt::model::DEFAULT_VEHICLE_TOML);
    std::fs::write(&path, text).unwrap();
    let o = study(&["model", "--vehicle", path.to_str().unwrap(), "--summary"]);
    let file = path.display().to_string();
    assert_fails_cleanly(&o, &[&file, "'front_axle'", "'mass'", "-650"]);
    let o = study(&["model", "--vehicle", "/no/such/vehicle.toml", "--summary"]);
    assert_fails_cleanly(&o, &["/no/such/vehicle.toml", "cannot read"]);
}

#[test]
fn a_bad_study_input_fails_cleanly() {
    let o = study(&["evaluate", "--variables", "d1", "--x", "1500,1500"]);
    assert_fails_cleanly(&o, &["x has 2 values", "15"]);
    let o = study(&["compare-optimisers", "--study", "/no/such/study.toml"]);
    assert_fails_cleanly(&o, &["/no/such/study.toml"]);
}
