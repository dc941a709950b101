//! Smooth unconstrained problems: Rosenbrock as a residual signal, 2-D and chained 10-D
//! (docs/design.md#9-optimisers), against argmin's test function and the known minimum (1, …, 1).

use super::problems::*;

#[test]
fn rosenbrock_matches_argmin_testfunctions() {
    for n in [2, 10] {
        let p = rosenbrock(n);
        for x in [
            p.start(),
            vec![0.3; n],
            (0..n).map(|i| 0.1 * i as f64 - 0.4).collect(),
        ] {
            let f = p.value(&x).unwrap();
            let reference = argmin_testfunctions::rosenbrock(&x);
            assert!(
                (f - reference).abs() < 1e-12 * (1.0 + reference),
                "n={n}: {f} vs {reference}"
            );
            let g = criterion_gradient(&p.form(), &p.linearise(&x).unwrap());
            let dg = argmin_testfunctions::rosenbrock_derivative(&x);
            assert!(dist(&g, &dg) < 1e-10 * (1.0 + dg.iter().fold(0.0_f64, |m, v| m.max(v.abs()))));
        }
    }
}

#[test]
fn rosenbrock_2d_every_method_reaches_the_minimum() {
    let p = rosenbrock(2);
    let one = [1.0, 1.0];
    let hj = run(&HookeJeeves::default(), &p, Budget::simulations(5000.0));
    assert!(hj.criterion_best < 1e-3 && dist(&hj.x_best, &one) < 0.05 && hj.evaluations < 2000.0);
    let nm = run(
        &NelderMead::default()
            .with_relative_sd_tolerance(1e-14)
            .unwrap(),
        &p,
        Budget::simulations(2000.0),
    );
    assert!(nm.criterion_best < 1e-9 && dist(&nm.x_best, &one) < 1e-4 && nm.evaluations < 500.0);
    let lb = run(&Lbfgs::default(), &p, Budget::simulations(2000.0));
    assert!(lb.criterion_best < 1e-12 && dist(&lb.x_best, &one) < 1e-6 && lb.evaluations < 300.0);
    let scp = run(&Scp::default(), &p, Budget::simulations(2000.0));
    assert!(
        scp.criterion_best < 1e-14 && dist(&scp.x_best, &one) < 1e-7 && scp.evaluations < 300.0
    );
    assert!(
        matches!(scp.termination, Termination::Converged(_)),
        "{}",
        scp.termination
    );
}

#[test]
fn rosenbrock_10d_gradient_methods_and_pattern_search() {
    let p = rosenbrock(10);
    let one = [1.0; 10];
    let lb = run(&Lbfgs::default(), &p, Budget::simulations(20000.0));
    assert!(lb.criterion_best < 1e-10 && dist(&lb.x_best, &one) < 1e-5 && lb.evaluations < 3000.0);
    let scp = run(&Scp::default(), &p, Budget::simulations(20000.0));
    assert!(
        scp.criterion_best < 1e-12 && dist(&scp.x_best, &one) < 1e-6 && scp.evaluations < 3000.0
    );
    let hj = run(&HookeJeeves::default(), &p, Budget::simulations(100000.0));
    assert!(hj.criterion_best < 0.05 && hj.criterion_best < 1e-3 * hj.criterion_start);
}
