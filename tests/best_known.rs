//! The committed best-known optima (studies/best-known.json,
//! docs/design.md#11-certified-optima-and-the-benchmark-protocol): all 12 cases of the paper study,
//! every certificate passed (local checks and ≥ 3 starts), the nesting f*(d3) ≤ min(f*(d1), f*(d2),
//! constant seat) per bump × criterion, three x* replayed (an Ω1 f*, an Ω2 f*, an Ω_ref) to 1e-9
//! relative on the vehicle they were certified on, and every x* whose seat travel stays within the
//! end stops replayed unchanged with them.

use seatopt::objective::{Objective, SeatObjective};
use seatopt::simulation::manoeuvre::Manoeuvre;
use seatopt::study::case::case_settings;
use seatopt::study::certify::BestKnownFile;
use seatopt::study::definition::StudyDefinition;
use seatopt::study::inputs::load_vehicle;

fn load() -> BestKnownFile {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/studies/best-known.json");
    let text = std::fs::read_to_string(path).expect("studies/best-known.json is committed");
    serde_json::from_str(&text).expect("a best-known file")
}

#[test]
fn every_case_is_stored_locally_certified_and_nested() {
    let bk = load();
    let def = StudyDefinition::default_study();
    let ids: Vec<String> = def.cases().iter().map(|c| c.id()).collect();
    let stored: Vec<&str> = bk.cases.iter().map(|c| c.case.as_str()).collect();
    assert_eq!(stored, ids);
    for c in &bk.cases {
        let cert = &c.certificate;
        assert_eq!(c.x_star.len(), c.names.len());
        assert_eq!(cert.f, c.f_star);
        // The local checks of docs/design.md#11-certified-optima-and-the-benchmark-protocol pass at
        // every x*: no ±1e-3 coordinate move improves f, SCP's convex model predicts < 1e-4·f, and
        // for Ω2 ‖g_P‖∞ ≤ 1e-3·f.
        assert!(
            cert.coordinate_moves.passed && cert.model_decrease.passed,
            "{}: {cert:?}",
            c.case
        );
        assert_eq!(cert.projected_gradient.is_some(), c.criterion == "omega2");
        assert!(cert.projected_gradient.as_ref().is_none_or(|g| g.passed));
        // The certificate passes exactly when the starts check does too, and it does: at
        // least 3 starts reached within 0.5 % of f*, counted again here from the runs.
        assert_eq!(cert.passed, cert.starts.passed, "{}", c.case);
        assert!(cert.passed, "{}: {cert:?}", c.case);
        let mut bests: Vec<(&str, f64)> = Vec::new();
        for r in &c.runs {
            match bests.iter_mut().find(|b| b.0 == r.start) {
                Some(b) => b.1 = b.1.min(r.best),
                None => bests.push((&r.start, r.best)),
            }
        }
        let reached = bests.iter().filter(|b| b.1 <= c.f_star * 1.005).count();
        assert!(reached >= 3, "{}: {reached} starts within 0.5 %", c.case);
        // Polishing only improves: f* is no worse than any run's best.
        assert!(c.runs.iter().all(|r| c.f_star <= r.best), "{}", c.case);
    }
    assert!(bk.all_passed);
    assert_eq!(bk.nesting.len(), 4);
    assert!(
        bk.nesting.iter().all(|n| n.holds && n.d3 <= n.bound),
        "{:?}",
        bk.nesting
    );
}

#[test]
fn three_optima_replay_to_their_stored_values() {
    let bk = load();
    let def = StudyDefinition::default_study();
    // Certified before the seat had end stops: replayed on that vehicle (the optima that stay
    // inside the stops replay unchanged with them, below).
    let mut model = load_vehicle(None).unwrap();
    model.seat.as_mut().unwrap().end_stops = None;
    for (id, what) in [
        ("smooth-omega1-d3", "f"),
        ("sharp-omega2-d1", "f"),
        ("sharp-omega1-d2", "omega_ref"),
    ] {
        let case = def.cases().into_iter().find(|c| c.id() == id).unwrap();
        let stored = bk.case(id).unwrap();
        let m = Manoeuvre::new(&model, &case.bump, &def.manoeuvre).unwrap();
        let s = case_settings(
            &model,
            case.criterion,
            case.variables,
            def.manoeuvre.duration,
        );
        let obj = SeatObjective::new(&m, s).unwrap();
        let (got, want) = match what {
            "f" => (obj.value(&stored.x_star).unwrap(), stored.f_star),
            _ => (obj.omega_ref(&stored.x_star).unwrap(), stored.omega_ref),
        };
        assert!(
            (got - want).abs() <= 1e-9 * want.abs(),
            "{id} {what}: {got} vs {want}"
        );
    }
}

/// The end stops act beyond ±75 mm only: every optimum whose travel stays inside replays to
/// its stored f* with them. Those that reach the stops are printed (their f* moved; they need
/// recertifying with the stops).
#[test]
fn optima_inside_the_end_stops_replay_unchanged_with_them() {
    let bk = load();
    let def = StudyDefinition::default_study();
    let model = load_vehicle(None).unwrap();
    let stops = model
        .seat
        .as_ref()
        .unwrap()
        .end_stops
        .expect("the truck's end stops");
    let mut inside = 0;
    for case in def.cases() {
        let id = case.id();
        let stored = bk.case(&id).unwrap();
        let m = Manoeuvre::new(&model, &case.bump, &def.manoeuvre).unwrap();
        let s = case_settings(
            &model,
            case.criterion,
            case.variables,
            def.manoeuvre.duration,
        );
        let obj = SeatObjective::new(&m, s).unwrap();
        let schedule = obj.variables().schedule(&stored.x_star).unwrap();
        let run = m.simulate(&schedule).unwrap();
        let z = run
            .signals
            .column(run.signals.index("seat_travel_m").unwrap());
        let travel = z.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let got = obj.value(&stored.x_star).unwrap();
        let moved = (got - stored.f_star) / stored.f_star;
        eprintln!("{id}: travel {:.2} mm, f* moved {moved:.2e}", travel * 1e3);
        if travel <= stops.travel {
            inside += 1;
            assert_eq!(got, stored.f_star, "{id}: inside the stops, yet f* moved");
        }
    }
    assert!(
        inside >= def.cases().len() / 2,
        "{inside} optima inside the stops"
    );
}
