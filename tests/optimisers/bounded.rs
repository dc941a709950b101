//! Problems with active bounds (docs/design.md#9-optimisers): a quadratic whose minimum is clamped
//! by the box and bounded linear least squares solved independently by active-set enumeration.

use super::problems::*;

#[test]
fn quadratic_with_active_bounds_reaches_the_clamped_minimum() {
    let p = quadratic_with_active_bounds();
    let (x_star, f_star) = (vec![1.0, 0.0, 0.4, 1.0], 16.61);
    // (x tolerance, relative f tolerance, most simulation-equivalents)
    let tol = [
        (2e-3, 1e-3, 200.0),
        (1e-3, 1e-6, 3000.0),
        (1e-6, 1e-10, 200.0),
        (1e-9, 1e-10, 50.0),
    ];
    let methods: [&dyn Optimiser; 4] = [
        &HookeJeeves::default(),
        &NelderMead::default(),
        &Lbfgs::default(),
        &Scp::default(),
    ];
    for (m, (tx, tf, evals)) in methods.into_iter().zip(tol) {
        let r = run(m, &p, Budget::simulations(5000.0));
        assert!(
            r.evaluations < evals,
            "{}: {} evaluations",
            r.optimiser,
            r.evaluations
        );
        assert!(
            dist(&r.x_best, &x_star) < tx,
            "{}: {:?}",
            r.optimiser,
            r.x_best
        );
        assert!(
            (r.criterion_best - f_star).abs() < tf * f_star,
            "{}: {}",
            r.optimiser,
            r.criterion_best
        );
    }
}

#[test]
fn scp_solves_bounded_least_squares_in_one_accepted_step() {
    let p = bounded_lsq();
    let (x_star, f_star) = lsq_by_active_sets(&p);
    let active = (0..3)
        .filter(|&j| x_star[j] == p.lower[j] || x_star[j] == p.upper[j])
        .count();
    assert!(
        (1..3).contains(&active),
        "test problem should have active and free bounds: {x_star:?}"
    );
    let scp = Scp::default().with_initial_radius(1.0).unwrap();
    let r = run(&scp, &p, Budget::unlimited());
    // history: [linearise at start, value at the first trial, ...]: the first trial is x*.
    assert!(
        (r.history[1].best_criterion - f_star).abs() < 1e-9 * f_star,
        "{} vs {f_star}",
        r.history[1].best_criterion
    );
    assert!(
        dist(&r.x_best, &x_star) < 1e-7,
        "{:?} vs {x_star:?}",
        r.x_best
    );
    assert!(matches!(r.termination, Termination::Converged(_)));
    assert!(
        r.iterations <= 2,
        "one accepted step, then convergence: {} iterations",
        r.iterations
    );
}
