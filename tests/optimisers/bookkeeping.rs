//! Run bookkeeping (docs/design.md#9-optimisers, #11-certified-optima-and-the-benchmark-protocol):
//! budgets, CPU limit, interrupt, refused settings, the iteration limit and the log, failed
//! simulations, and what observers see (events, targets).

use super::problems::*;

#[test]
fn budget_is_respected_by_every_method() {
    let p = rosenbrock(10);
    let methods: [&dyn Optimiser; 4] = [
        &HookeJeeves::default(),
        &NelderMead::default(),
        &Lbfgs::default(),
        &Scp::default(),
    ];
    for m in methods {
        let r = run(m, &p, Budget::simulations(60.0));
        assert_eq!(
            r.termination,
            Termination::SimulationBudgetSpent,
            "{}",
            r.optimiser
        );
        assert!(
            r.evaluations >= 60.0 && r.evaluations < 60.0 + 11.0,
            "{}: {}",
            r.optimiser,
            r.evaluations
        );
    }
}

#[test]
fn cpu_budget_stops_the_run() {
    let mut p = rosenbrock(10);
    p.spin = 200_000;
    let budget = Budget {
        max_simulation_equivalents: None,
        max_cpu_seconds: Some(0.05),
    };
    let r = run(&HookeJeeves::default(), &p, budget);
    assert_eq!(r.termination, Termination::CpuBudgetSpent);
    eprintln!(
        "run cpu {} objective cpu {}",
        r.cpu_seconds,
        p.cost().cpu_seconds
    );
    assert!(r.cpu_seconds >= 0.05 && r.cpu_seconds >= p.cost().cpu_seconds * 0.9);
}

#[test]
fn interrupt_flag_ends_the_run_after_the_start() {
    let p = rosenbrock(2);
    let flag = Arc::new(AtomicBool::new(true));
    let r = Executor::new(Budget::unlimited())
        .with_interrupt(flag)
        .run(&HookeJeeves::default(), &p, &mut [])
        .unwrap();
    assert_eq!(r.termination, Termination::Interrupted);
    assert_eq!(r.evaluations, 1.0);
    assert_eq!(r.x_best, p.start());
    assert_eq!(r.delta_percent, 0.0);
}

#[test]
fn bad_settings_budgets_and_problems_are_refused_with_names() {
    let e = Scp::default()
        .with_radius_limits(0.5, 0.2)
        .unwrap_err()
        .to_string();
    assert!(e.contains("SCP") && e.contains("initial_radius"), "{e}");
    let e = Lbfgs::default()
        .with_line_search(0.5, 0.1)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("L-BFGS") && e.contains("c2") && e.contains("0.1"),
        "{e}"
    );
    let e = Lbfgs::default().with_memory(0).unwrap_err().to_string();
    assert!(e.contains("memory"), "{e}");
    let p = rosenbrock(2);
    let e = HookeJeeves::default()
        .run(&p, &Budget::simulations(-1.0), &mut [])
        .unwrap_err();
    assert!(
        matches!(
            e,
            OptimiseError::InvalidBudget {
                field: "max_simulation_equivalents",
                ..
            }
        ),
        "{e}"
    );
    let mut outside = rosenbrock(2);
    outside.start = vec![3.0, 0.0];
    let e = NelderMead::default()
        .run(&outside, &Budget::unlimited(), &mut [])
        .unwrap_err()
        .to_string();
    assert!(e.contains("x1") && e.contains('3'), "{e}");
    assert!(Executor::new(Budget::unlimited())
        .with_max_iterations(0)
        .is_err());
}

#[test]
fn iteration_limit_log_and_record_round_trip() {
    let p = rosenbrock(2);
    let mut log = LogObserver::new(Vec::new(), 5);
    let exec = Executor::new(Budget::unlimited())
        .with_max_iterations(4)
        .unwrap();
    let r = exec
        .run(&NelderMead::default(), &p, &mut [&mut log])
        .unwrap();
    assert_eq!(r.termination, Termination::MaxIterations);
    assert_eq!(r.iterations, 4);
    let text = String::from_utf8(log.into_inner()).unwrap();
    assert_eq!(text.lines().count(), 2 + r.history.len() / 5, "{text}");
    assert!(text.contains("iteration limit reached"));
    let json = serde_json::to_string(&r).unwrap();
    let back: RunRecord = serde_json::from_str(&json).unwrap();
    assert_eq!(back, r);
    assert!((r.omega_ref_before - p.omega_ref(&p.start()).unwrap()).abs() < 1e-12);
}

#[test]
fn failed_simulations_are_rejected_points_for_pattern_search() {
    let mut p = quadratic_with_active_bounds();
    p.fails = |x| x[0] > 0.75;
    let r = run(&HookeJeeves::default(), &p, Budget::simulations(3000.0));
    assert_eq!(r.termination, Termination::StepTolerance);
    assert!(r.x_best[0] <= 0.75 && r.x_best[0] > 0.74, "{:?}", r.x_best);
    assert!(
        dist(&r.x_best[1..], &[0.0, 0.4, 1.0]) < 2e-3,
        "{:?}",
        r.x_best
    );
}

/// One event, owned: x, value, feasible, improved, best (x, f), cost.
type Seen = (
    Vec<f64>,
    Option<f64>,
    bool,
    bool,
    Option<(Vec<f64>, f64)>,
    Cost,
);

/// Every event of a run, as an observer sees it.
#[derive(Default)]
struct EventLog {
    events: Vec<Seen>,
}

impl Observer for EventLog {
    fn on_evaluation(&mut self, e: &Evaluation<'_>) {
        let best = e.best.map(|(x, f)| (x.to_vec(), f));
        self.events
            .push((e.x.to_vec(), e.value, e.feasible, e.improved, best, e.cost));
    }
}

#[test]
fn observers_see_x_the_best_point_and_the_cost_and_record_target_hits() {
    let p = quadratic_with_active_bounds();
    let mut log = EventLog::default();
    let f_start = p.value(&p.start()).unwrap();
    // Three targets: reached at the start, reached later, never reached.
    let mut targets = TargetObserver::new(&[f_start, 0.5 * f_start, -1.0]);
    let r = Executor::new(Budget::simulations(400.0))
        .run(&HookeJeeves::default(), &p, &mut [&mut log, &mut targets])
        .unwrap();
    // The best point in each event is the minimum over the feasible values seen so far.
    let mut best: Option<(Vec<f64>, f64)> = None;
    for (x, value, feasible, improved, seen, _) in &log.events {
        assert_eq!(
            *feasible,
            p.lower
                .iter()
                .zip(&p.upper)
                .zip(x)
                .all(|((l, u), v)| l <= v && v <= u)
        );
        let better = *feasible && value.is_some_and(|v| best.as_ref().is_none_or(|b| v < b.1));
        if better {
            best = Some((x.clone(), value.unwrap()));
        }
        assert_eq!(*improved, better);
        assert_eq!(seen, &best);
    }
    assert_eq!(best.unwrap(), (r.x_best.clone(), r.criterion_best));
    let costs: Vec<f64> = log
        .events
        .iter()
        .map(|e| e.5.simulation_equivalents)
        .collect();
    assert!(costs.windows(2).all(|w| w[1] >= w[0]));
    assert!((costs.last().unwrap() - r.evaluations).abs() < 1e-9);
    // Target hits agree with the history: the first point whose best reaches the target.
    let hits = targets.hits();
    assert_eq!(hits[0].unwrap().calls, 1);
    assert!(hits[2].is_none());
    let hit = hits[1].expect("half the start value is reached");
    let first = r
        .history
        .iter()
        .position(|h| h.best_criterion <= 0.5 * f_start)
        .unwrap();
    assert_eq!(
        hit.simulation_equivalents,
        r.history[first].simulation_equivalents
    );
    assert_eq!(hit.cpu_seconds, r.history[first].cpu_seconds);
    assert!(hit.value <= 0.5 * f_start && hit.calls == first + 1);
}
