//! The control study's summary figures (docs/control.md#the-control-study): per controller
//! the median and smallest fraction of the admissible limit over the bump and CSV-road
//! scenarios, where it is not better than skyhook, its largest per-step p99; and the targets
//! for MPC and for the learned policy, each with the measured figure.

use super::controllers::ControllerKind;
use super::definition::ControlStudy;
use super::rows::Row;

/// One controller's summary over the scenarios with a limit.
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerSummary {
    /// The controller.
    pub controller: ControllerKind,
    /// Median fraction of the limit over the (scenario, criterion) pairs with a limit.
    pub median_fraction: f64,
    /// Smallest fraction.
    pub min_fraction: f64,
    /// Pairs (scenario, criterion) it ran on, limit or not.
    pub pairs: usize,
    /// Pairs where its criterion is not below skyhook's ("id criterion"; empty for skyhook
    /// and the reference seat).
    pub not_better_than_skyhook: Vec<String>,
    /// Pairs with travel beyond the end stops.
    pub end_stop_hits: usize,
    /// Largest per-step p99 over its runs, µs.
    pub max_p99_us: f64,
}

/// The median of `v` (NaN when empty; NaNs left out).
pub fn median(v: &[f64]) -> f64 {
    let mut v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Skyhook's criterion on the same scenario and criterion as `row`.
fn skyhook_value(rows: &[Row], row: &Row) -> Option<f64> {
    rows.iter()
        .find(|r| {
            r.controller == Some(ControllerKind::Skyhook)
                && r.scenario.id == row.scenario.id
                && r.criterion == row.criterion
        })
        .map(|r| r.criterion_value)
}

/// Every controller's summary, in the study's order.
pub fn summaries(study: &ControlStudy, rows: &[Row]) -> Vec<ControllerSummary> {
    study
        .controllers
        .iter()
        .map(|&c| {
            let mine: Vec<&Row> = rows.iter().filter(|r| r.controller == Some(c)).collect();
            let fractions: Vec<f64> = mine
                .iter()
                .filter(|r| r.scenario.group.has_limit())
                .map(|r| r.fraction_of_limit)
                .collect();
            let not_better = mine
                .iter()
                .filter(|r| skyhook_value(rows, r).is_some_and(|s| r.criterion_value >= s))
                .map(|r| format!("{} {}", r.scenario.id, r.criterion.name()))
                .collect();
            ControllerSummary {
                controller: c,
                median_fraction: median(&fractions),
                min_fraction: fractions
                    .iter()
                    .copied()
                    .filter(|f| f.is_finite())
                    .fold(f64::NAN, f64::min),
                pairs: mine.len(),
                not_better_than_skyhook: if matches!(
                    c,
                    ControllerKind::Skyhook | ControllerKind::Reference
                ) {
                    Vec::new()
                } else {
                    not_better
                },
                end_stop_hits: mine.iter().filter(|r| r.end_stop_hit).count(),
                max_p99_us: mine
                    .iter()
                    .filter_map(|r| r.step.map(|s| s.p99_us))
                    .fold(0.0, f64::max),
            }
        })
        .collect()
}

/// Whether `row` is one of the design cases (a bump at the design speed, nominal driver, no
/// shift, nominal height: the speed group's design-speed scenario).
pub fn is_design_case(study: &ControlStudy, row: &Row) -> bool {
    row.scenario.is_design_case(study)
}

/// The targets for MPC, each as (target, measured, reached).
pub fn mpc_targets(study: &ControlStudy, rows: &[Row]) -> Vec<(String, String, bool)> {
    let mpc: Vec<&Row> = rows
        .iter()
        .filter(|r| r.controller == Some(ControllerKind::Mpc))
        .collect();
    if mpc.is_empty() {
        return Vec::new();
    }
    let design: Vec<String> = mpc
        .iter()
        .filter(|r| is_design_case(study, r))
        .map(|r| {
            format!(
                "{} {}: {:.3}",
                r.scenario.bump.map_or("", |b| b.name()),
                r.criterion.name(),
                r.fraction_of_limit
            )
        })
        .collect();
    let design_ok = mpc
        .iter()
        .filter(|r| is_design_case(study, r))
        .all(|r| r.fraction_of_limit >= 0.9);
    let bump_fractions: Vec<f64> = mpc
        .iter()
        .filter(|r| r.scenario.bump.is_some())
        .map(|r| r.fraction_of_limit)
        .collect();
    let m = median(&bump_fractions);
    // Only the pairs with a limit have a fraction (`--limits design-cases` leaves the others
    // without): the target is met only when every bump pair has one.
    let with_limit = bump_fractions.iter().filter(|f| f.is_finite()).count();
    let losses: Vec<String> = mpc
        .iter()
        .filter(|r| r.scenario.bump.is_some())
        .filter(|r| skyhook_value(rows, r).is_some_and(|s| r.criterion_value >= s))
        .map(|r| format!("{} {}", r.scenario.id, r.criterion.name()))
        .collect();
    let period_us = study.sampling.control_period_ms * 1e3;
    let p99 = mpc
        .iter()
        .filter_map(|r| r.step.map(|s| s.p99_us))
        .fold(0.0, f64::max);
    vec![
        (
            "MPC ≥ 0.9 of the limit's improvement on the design cases".into(),
            design.join("; "),
            design_ok,
        ),
        (
            "median over bump scenarios and criteria ≥ 0.8".into(),
            format!(
                "{m:.3} over the {with_limit} of {} pairs with a limit",
                bump_fractions.len()
            ),
            m >= 0.8 && with_limit == bump_fractions.len(),
        ),
        (
            "MPC beats skyhook on every bump scenario and criterion".into(),
            if losses.is_empty() {
                "everywhere".into()
            } else {
                format!("not on {} pairs: {}", losses.len(), losses.join(", "))
            },
            losses.is_empty(),
        ),
        (
            format!("step p99 ≤ T_c = {period_us:.0} µs in every scenario"),
            format!("largest p99 {p99:.0} µs"),
            p99 <= period_us,
        ),
    ]
}

/// The learned policy's targets (docs/policy.md#the-control-study), each as (target,
/// measured, reached): it beats skyhook on every bump pair, its mean fraction of the limit is
/// within 0.1 of MPC's over the pairs where both have one, its step p99 ≤ 50 µs.
pub fn policy_targets(rows: &[Row]) -> Vec<(String, String, bool)> {
    let of = |c: ControllerKind| -> Vec<&Row> {
        rows.iter()
            .filter(|r| r.controller == Some(c) && r.scenario.bump.is_some())
            .collect()
    };
    let (policy, mpc) = (of(ControllerKind::Policy), of(ControllerKind::Mpc));
    if policy.is_empty() {
        return Vec::new();
    }
    let losses: Vec<String> = policy
        .iter()
        .filter(|r| skyhook_value(rows, r).is_some_and(|s| r.criterion_value >= s))
        .map(|r| format!("{} {}", r.scenario.id, r.criterion.name()))
        .collect();
    let pairs: Vec<(f64, f64)> = policy
        .iter()
        .filter_map(|p| {
            let m = mpc
                .iter()
                .find(|m| m.scenario.id == p.scenario.id && m.criterion == p.criterion)?;
            (p.fraction_of_limit.is_finite() && m.fraction_of_limit.is_finite())
                .then_some((p.fraction_of_limit, m.fraction_of_limit))
        })
        .collect();
    let n = pairs.len().max(1) as f64;
    let mean_policy = pairs.iter().map(|p| p.0).sum::<f64>() / n;
    let mean_mpc = pairs.iter().map(|p| p.1).sum::<f64>() / n;
    let p99 = rows
        .iter()
        .filter(|r| r.controller == Some(ControllerKind::Policy))
        .filter_map(|r| r.step.map(|s| s.p99_us))
        .fold(0.0, f64::max);
    vec![
        (
            "policy beats skyhook on every bump scenario and criterion".into(),
            if losses.is_empty() {
                "everywhere".into()
            } else {
                format!("not on {} of {} pairs: {}", losses.len(), policy.len(), losses.join(", "))
            },
            losses.is_empty(),
        ),
        (
            "policy's mean fraction of the limit within 0.1 of MPC's".into(),
            format!(
                "policy {mean_policy:.3}, MPC {mean_mpc:.3} over the {} bump pairs where both have one",
                pairs.len()
            ),
            !pairs.is_empty() && mean_policy >= mean_mpc - 0.1,
        ),
        (
            "policy step p99 ≤ 50 µs".into(),
            format!("largest p99 {p99:.1} µs"),
            p99 <= 50.0,
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_by_hand() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert_eq!(median(&[f64::NAN, 5.0]), 5.0);
        assert!(median(&[]).is_nan());
    }
}
