//! `study limit --quick` end to end (docs/design.md#12-multi-fidelity-optimisation to
//! #13-robustness-and-real-time-alternatives): the files it writes, and the relations the
//! semi-active limit must satisfy on the full vehicle — at least as good as every parametrised
//! design on the optimised criterion, its replay agreeing with the decoupled prediction within the
//! decoupling error measured along the loop — and the resumed rerun.

use std::process::Command;

use seatopt::study::limit::cases::CaseResult;

/// Runs `study limit --quick --out DIR` and returns the case.
fn quick(dir: &std::path::Path) -> (CaseResult, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_study"))
        .args(["limit", "--quick", "--out"])
        .arg(dir)
        .output()
        .expect("running study limit");
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(dir.join("cases/smooth_omega1.json")).unwrap();
    (serde_json::from_str(&text).unwrap(), stdout)
}

#[test]
fn quick_limit_study() {
    let dir = std::env::temp_dir().join(format!("seatopt-limit-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (case, stdout) = quick(&dir);
    assert!(stdout.contains("1 cases computed"), "{stdout}");
    for f in ["limit.md", "limit.csv", "limit_smooth.svg"] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let csv = std::fs::read_to_string(dir.join("limit.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "case,design,criterion,criterion_ratio,delta_percent,fraction_of_limit,travel_mm,\
         half_step_shift_percent"
    );
    assert_eq!(lines.count(), case.designs.len());

    let designs = &case.designs;
    let (reference, admissible) = (&designs[0], designs.last().unwrap());
    let limit = &designs[designs.len() - 2];
    assert_eq!(reference.design, "reference");
    assert_eq!(limit.design, "limit, unconstrained");
    assert_eq!(admissible.design, "admissible limit");
    // The admissible limit: within the end stops, better than the passive optimum (a
    // constant command is a constant seat through the lag), its own row the table's
    // fraction 1, and its criterion resolved: half the output step moves it by < 0.5 %.
    assert!(
        admissible.travel_m <= 0.075,
        "travel {}",
        admissible.travel_m
    );
    assert!(
        (admissible.criterion - case.admissible.criterion).abs() < 1e-12 * admissible.criterion
    );
    let last_row = csv.lines().last().unwrap();
    assert!(
        last_row.contains("admissible limit,") && last_row.contains(",1.0000,"),
        "{last_row}"
    );
    assert!(
        case.admissible.resolution_shift() < 5e-3,
        "half step: {} vs {}",
        case.admissible.criterion_at_half_step,
        case.admissible.criterion
    );
    let kept = case.admissible.rounds.iter().filter(|r| r.accepted);
    assert!(kept.clone().all(|r| r.travel_m.unwrap() <= 0.075));
    // The unconstrained limit is at least as good as every parametrised design (full
    // model, Ω1), and the nested schedules improve on the passive optimum, which improves
    // on the reference.
    for d in designs
        .iter()
        .filter(|d| d.n_d.is_some() && d.design != "admissible limit")
    {
        assert!(
            limit.criterion <= d.criterion * (1.0 + 1e-12),
            "limit {} vs {} {}",
            limit.criterion,
            d.design,
            d.criterion
        );
    }
    let by = |name: &str| designs.iter().find(|d| d.design.starts_with(name)).unwrap();
    // ... and than the causal skyhook law.
    assert!(limit.criterion < by("skyhook").criterion);
    assert!(admissible.criterion < by("passive").criterion);
    assert!(by("passive").criterion < reference.criterion);
    assert!(by("d3, 30").criterion <= by("d3, 15").criterion.min(by("passive").criterion));
    // Each criterion is the full run's own Ω1.
    for d in designs {
        assert!((d.criterion - d.metrics.omega1).abs() < 1e-12 * d.criterion);
        assert!(
            d.travel_m > 0.0 && d.travel_m < 0.2,
            "{} travel {}",
            d.design,
            d.travel_m
        );
    }
    // Replay against prediction: the decoupled model on its own floor is within 0.5 % of
    // the full model at the reference seat and at the limit; along the loop, the limit's
    // last kept replay agrees with its prediction to within 1 % and no worse than the first
    // round's error (the floor re-recorded at the iterate).
    assert!(
        case.model_error.0 < 5e-3 && case.model_error.1 < 5e-3,
        "{:?}",
        case.model_error
    );
    let kept: Vec<_> = case.limit_rounds.iter().filter(|r| r.accepted).collect();
    assert!(!kept.is_empty(), "{:?}", case.limit_rounds);
    let last = kept.last().unwrap();
    assert!((last.full - limit.criterion).abs() < 1e-9 * limit.criterion);
    assert!(last.decoupling_error < 1e-2, "{:?}", case.limit_rounds);
    assert!(last.decoupling_error <= case.limit_rounds[0].decoupling_error + 1e-12);
    // The limit's last SCP point is first-order stationary on its corrected model.
    assert!(case.limit_criticality < 1e-5, "{}", case.limit_criticality);

    // A rerun into the same folder reuses the case and rewrites the same table.
    let (again, stdout) = quick(&dir);
    assert!(stdout.contains("0 cases computed, 1 reused"), "{stdout}");
    assert_eq!(again, case);
    assert_eq!(std::fs::read_to_string(dir.join("limit.csv")).unwrap(), csv);
    let _ = std::fs::remove_dir_all(&dir);
}
