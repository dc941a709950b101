//! Tests of the decision variables (docs/design.md#7-decision-variables-and-penalties): layout,
//! splines, influence windows, bounds and refused settings.

use super::*;

fn vars(set: VariableSet) -> DecisionVariables {
    DecisionVariables::new(&VariableSettings::new(set)).unwrap()
}

/// Sample times covering t < t_1, every node, and t > t_e.
fn sample_times() -> Vec<f64> {
    (0..=3500).map(|k| k as f64 * 1e-3).collect()
}

#[test]
fn nodes_bounds_and_layout_of_d3() {
    let v = vars(VariableSet::D3);
    assert_eq!(v.dimension(), 30);
    for (i, &t) in v.node_times().iter().enumerate() {
        assert!((t - 0.2 * (i + 1) as f64).abs() < 1e-12);
    }
    let names = v.names();
    assert_eq!(names[0], "damping_t0.20");
    assert_eq!(names[14], "damping_t3.00");
    assert_eq!(names[15], "stiffness_t0.20");
    assert_eq!(names[29], "stiffness_t3.00");
    assert!(v.lower_bounds()[..15].iter().all(|&b| b == 10.0));
    assert!(v.upper_bounds()[..15].iter().all(|&b| b == 4000.0));
    assert!(v.lower_bounds()[15..].iter().all(|&b| b == 1e4));
    assert!(v.upper_bounds()[15..].iter().all(|&b| b == 1.5e5));
    let start = v.start();
    assert!(start[..15].iter().all(|&x| x == 1500.0));
    assert!(start[15..].iter().all(|&x| x == 90_000.0));
    assert_eq!((v.node_of(0), v.node_of(14), v.node_of(15)), (0, 14, 0));
    assert_eq!(v.node_of(29), 14);
    // Node values land on the right parameter and node.
    let x: Vec<f64> = (0..30)
        .map(|k| {
            if k < 15 {
                100.0 + k as f64
            } else {
                2e4 + 1e3 * (k - 15) as f64
            }
        })
        .collect();
    let s = v.schedule(&x).unwrap();
    for j in 0..15 {
        let t = v.node_times()[j];
        assert!((s.damping(t) - (100.0 + j as f64)).abs() < 1e-9);
        assert!((s.stiffness(t) - (2e4 + 1e3 * j as f64)).abs() < 1e-9);
    }
    // Linear between nodes, held before t_1.
    assert!((s.damping(0.3) - 100.5).abs() < 1e-9);
    assert_eq!(s.damping(0.05), 100.0);
}

#[test]
fn single_sets_keep_the_other_parameter_at_its_reference() {
    let d1 = vars(VariableSet::D1);
    assert_eq!(d1.dimension(), 15);
    assert_eq!(d1.names()[3], "damping_t0.80");
    assert!(d1.lower_bounds().iter().all(|&b| b == 10.0));
    let s = d1.schedule(&[400.0; 15]).unwrap();
    let d2 = vars(VariableSet::D2);
    assert_eq!(d2.names()[14], "stiffness_t3.00");
    assert!(d2.upper_bounds().iter().all(|&b| b == 1.5e5));
    let s2 = d2.schedule(&[5e4; 15]).unwrap();
    for t in sample_times() {
        assert_eq!((s.damping(t), s.stiffness(t)), (400.0, 90_000.0));
        assert_eq!((s2.damping(t), s2.stiffness(t)), (1500.0, 5e4));
    }
}

#[test]
fn start_schedule_is_the_constant_reference() {
    let reference = SeatSchedule::constant(90_000.0, 1500.0);
    for set in VariableSet::ALL {
        let v = vars(set);
        let s = v.schedule(&v.start()).unwrap();
        for t in sample_times() {
            assert_eq!(s.damping(t), reference.damping(t));
            assert_eq!(s.stiffness(t), reference.stiffness(t));
        }
    }
}

#[test]
fn a_node_changes_the_schedule_only_on_its_support() {
    for set in VariableSet::ALL {
        let v = vars(set);
        let base = v.schedule(&v.start()).unwrap();
        for k in 0..v.dimension() {
            let j = v.node_of(k);
            let mut x = v.start();
            x[k] += 100.0;
            let s = v.schedule(&x).unwrap();
            let start = v.influence_start(k);
            let end = v.node_times().get(j + 1).copied().unwrap_or(f64::INFINITY);
            let mut changed = 0;
            for t in sample_times() {
                let dd = s.damping(t) - base.damping(t);
                let dc = s.stiffness(t) - base.stiffness(t);
                if dd != 0.0 || dc != 0.0 {
                    assert!(t > start && t < end || (j == 0 && t <= start), "{k} at {t}");
                    changed += 1;
                }
            }
            assert!(changed > 0);
            // The influence is tight: just after its start the schedule has changed.
            let t = if j == 0 { 0.0 } else { start + 1e-3 };
            let d = (s.damping(t) - base.damping(t)) + (s.stiffness(t) - base.stiffness(t));
            assert!(d > 0.0, "variable {k} has no effect just after {start}");
        }
    }
}

#[test]
fn influence_starts_by_hand() {
    let v = vars(VariableSet::D1);
    assert_eq!(v.influence_start(0), 0.0);
    assert!((v.influence_start(1) - 0.2).abs() < 1e-12);
    assert!((v.influence_start(14) - 2.8).abs() < 1e-12);
    // Σ (t_e − t_{i−1})/t_e = 1 + Σ_{i=2}^{15} (1 − (i−1)/15) = 15 − 105/15 = 8.
    let sum = |v: &DecisionVariables| -> f64 {
        (0..v.dimension())
            .map(|k| (v.duration() - v.influence_start(k)) / v.duration())
            .sum()
    };
    assert!((sum(&v) - 8.0).abs() < 1e-12);
    assert!((sum(&vars(VariableSet::D3)) - 16.0).abs() < 1e-12);
}

#[test]
fn bounds_are_checked_by_name() {
    let v = vars(VariableSet::D3);
    assert!(v.check_bounds(&v.start()).is_ok());
    assert!(v.check_bounds(v.lower_bounds()).is_ok());
    assert!(v.check_bounds(v.upper_bounds()).is_ok());
    let mut x = v.start();
    x[3] = 5000.0;
    let e = v.check_bounds(&x).unwrap_err();
    assert!(e.contains("damping_t0.80") && e.contains("5000") && e.contains("[10, 4000]"));
    let mut x = v.start();
    x[16] = f64::NAN;
    assert!(v.check_bounds(&x).unwrap_err().contains("stiffness_t0.40"));
    assert!(v.check_bounds(&[1.0; 3]).unwrap_err().contains("3 values"));
    assert!(v.schedule(&[1.0; 29]).unwrap_err().contains("29 values"));
}

#[test]
fn names_stay_distinct_for_fine_nodes() {
    let settings = VariableSettings {
        n_d: 1000,
        ..VariableSettings::new(VariableSet::D1)
    };
    let names = DecisionVariables::new(&settings).unwrap().names();
    assert_eq!(names[0], "damping_t0.003");
    let mut unique = names.clone();
    unique.dedup();
    assert_eq!(unique.len(), 1000);
}

#[test]
fn set_names_parse_and_serialise() {
    for set in VariableSet::ALL {
        assert_eq!(set.name().parse::<VariableSet>().unwrap(), set);
        let json = serde_json::to_string(&set).unwrap();
        assert_eq!(json, format!("\"{}\"", set.name()));
        assert_eq!(serde_json::from_str::<VariableSet>(&json).unwrap(), set);
    }
    assert_eq!(" D3 ".parse::<VariableSet>().unwrap(), VariableSet::D3);
    let e = "d4".parse::<VariableSet>().unwrap_err();
    assert!(
        e.contains("'d4'") && e.contains("d1") && e.contains("d3"),
        "{e}"
    );
    assert!(serde_json::from_str::<VariableSet>("\"d4\"").is_err());
}

#[test]
fn settings_defaults_from_a_file() {
    let s: VariableSettings = serde_json::from_str(r#"{"set": "d2"}"#).unwrap();
    assert_eq!(s, VariableSettings::new(VariableSet::D2));
    let s: VariableSettings =
        serde_json::from_str(r#"{"set": "d1", "n_d": 5, "damping_bounds": [20, 3000]}"#).unwrap();
    assert_eq!((s.n_d, s.damping_bounds), (5, (20.0, 3000.0)));
    assert!(serde_json::from_str::<VariableSettings>(r#"{"set": "d1", "nd": 5}"#).is_err());
}

#[test]
fn invalid_settings_name_field_and_value() {
    type Edit = fn(&mut VariableSettings);
    let cases: [(Edit, &str); 6] = [
        (|s| s.n_d = 0, "n_d = 0"),
        (|s| s.duration = -1.0, "duration = -1"),
        (
            |s| s.damping_bounds = (4000.0, 10.0),
            "damping_bounds = (4000, 10)",
        ),
        (
            |s| s.stiffness_bounds = (f64::NAN, 1.0),
            "stiffness_bounds = (NaN, 1)",
        ),
        (|s| s.reference_damping = 5000.0, "reference_damping = 5000"),
        (|s| s.reference_stiffness = 0.0, "reference_stiffness = 0"),
    ];
    for (edit, want) in cases {
        let mut settings = VariableSettings::new(VariableSet::D3);
        edit(&mut settings);
        let e = DecisionVariables::new(&settings).unwrap_err().to_string();
        assert!(e.contains(want), "{e} does not name {want}");
    }
    // A fixed parameter need not lie within the bounds of its unused variable set.
    let d2 = VariableSettings {
        reference_damping: 5000.0,
        ..VariableSettings::new(VariableSet::D2)
    };
    assert!(DecisionVariables::new(&d2).is_ok());
}
