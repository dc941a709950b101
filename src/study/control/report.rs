//! Tables of the control study (docs/control.md#the-control-study): `control.md` (the summary
//! per controller, the targets for MPC with the measured figures, the design cases,
//! then one table per scenario group and criterion) and `control.csv` (one row per scenario,
//! criterion and controller, the admissible limit as `limit`), plus the figure.

use std::fmt::Write as _;
use std::path::Path;

use super::definition::{ControlStudy, LimitScope};
use super::plots::write_figures;
use super::results::{delta_percent, LimitResult, RunResult};
use super::rows::{rows, Row};
use super::scenario::Group;
use super::summary::{is_design_case, mpc_targets, policy_targets, summaries};
use crate::study::error::Result;
use crate::study::io::write_text_atomic;

/// Writes the tables and the figure; returns the file names, relative to `out`.
pub fn write_all(
    study: &ControlStudy,
    runs: &[RunResult],
    limits: &[LimitResult],
    out: &Path,
) -> Result<Vec<String>> {
    let rows = rows(runs, limits);
    let provenance = crate::study::certify::provenance();
    write_text_atomic(
        &out.join("control.md"),
        &(markdown(study, &rows, limits) + &provenance),
    )?;
    write_text_atomic(&out.join("control.csv"), &csv(study, &rows))?;
    let mut names = vec!["control.md".to_string(), "control.csv".to_string()];
    names.extend(write_figures(study, &rows, &out.join("figures"))?);
    Ok(names)
}

/// A number for a table: `–` when not finite.
fn num(v: f64, digits: usize) -> String {
    if v.is_finite() {
        format!("{v:.digits$}")
    } else {
        "–".into()
    }
}

fn markdown(study: &ControlStudy, rows: &[Row], limits: &[LimitResult]) -> String {
    let mut s = String::new();
    let sm = &study.sampling;
    let _ = writeln!(
        s,
        "# Real-time seat control\n\nEvery controller sampled every T_c = {} ms, its (c, d) \
         held and realised through a first-order actuator lag τ = {} ms; preview 0–{} m at {} m \
         (noise σ = {} m). Gains and costs tuned per criterion on each design case ({} km/h, \
         driver {} kg). Δ: change against the reference seat in the same scenario; fraction: \
         (J_reference − J)/(J_reference − J_limit) against the admissible limit (travel within \
         the ±{} mm end stops, same actuator lag). **HIT**: travel beyond the end stops. \
         `mpc-oracle` is handed the true floor motion: an upper bound, not a controller. Step \
         times: each controller's own compute per period, measured in the run.\n",
        sm.control_period_ms,
        sm.actuator_lag_ms,
        sm.preview_range_m,
        sm.preview_spacing_m,
        sm.preview_noise_m,
        study.base.design_speed_kmh,
        study.base.nominal_driver_mass_kg,
        study.base.end_stop_m * 1e3
    );
    let scope = match study.limits {
        LimitScope::All => "every bump and CSV-road scenario",
        LimitScope::DesignCases => {
            "the design cases only (this run: the other scenarios have no fraction)"
        }
        LimitScope::None => "no scenario (this run: no fractions)",
    };
    let _ = writeln!(s, "Admissible limits computed on {scope}.\n");
    summary_section(&mut s, study, rows);
    limit_status(&mut s, limits);
    let design: Vec<&Row> = rows.iter().filter(|r| is_design_case(study, r)).collect();
    if !design.is_empty() {
        table(&mut s, "Design cases", &design, true);
    }
    for (group, title) in Group::ALL {
        for &criterion in &study.criteria {
            let mine: Vec<&Row> = rows
                .iter()
                .filter(|r| r.scenario.group == group && r.criterion == criterion)
                .collect();
            if !mine.is_empty() {
                let title = format!("{title}, {}", criterion.name());
                table(&mut s, &title, &mine, group.has_limit());
            }
        }
    }
    s
}

/// The summary per controller and the MPC targets.
fn summary_section(s: &mut String, study: &ControlStudy, rows: &[Row]) {
    let _ = writeln!(
        s,
        "## Summary\n\nFractions over the bump and CSV-road scenarios and criteria; \"not better \
         than skyhook\": pairs (scenario, criterion, random roads included) where its criterion \
         is not below skyhook's.\n\n| controller | median fraction | smallest | pairs | not better \
         than skyhook | end-stop hits | largest step p99 µs |\n|---|---|---|---|---|---|---|"
    );
    for c in summaries(study, rows) {
        let label = if c.controller.is_upper_bound() {
            format!("{} (upper bound)", c.controller)
        } else {
            c.controller.to_string()
        };
        let _ = writeln!(
            s,
            "| {label} | {} | {} | {} | {} | {} | {:.1} |",
            num(c.median_fraction, 3),
            num(c.min_fraction, 3),
            c.pairs,
            c.not_better_than_skyhook.len(),
            c.end_stop_hits,
            c.max_p99_us
        );
    }
    let mut targets = mpc_targets(study, rows);
    targets.extend(policy_targets(rows));
    if !targets.is_empty() {
        let _ = writeln!(s, "\n| target | measured | reached |\n|---|---|---|");
        for (target, measured, ok) in targets {
            let _ = writeln!(
                s,
                "| {target} | {measured} | {} |",
                if ok { "yes" } else { "**no**" }
            );
        }
    }
    for c in summaries(study, rows) {
        if !c.not_better_than_skyhook.is_empty() {
            let _ = writeln!(
                s,
                "\n{} is not better than skyhook on: {}.",
                c.controller,
                c.not_better_than_skyhook.join(", ")
            );
        }
    }
    s.push('\n');
}

/// Every admissible limit: its replay (the table's value) beside its own run, the criterion
/// at half its step, travel and how its loop ended.
fn limit_status(s: &mut String, limits: &[LimitResult]) {
    if limits.is_empty() {
        return;
    }
    let cpu: f64 = limits.iter().map(|l| l.cpu_seconds).sum();
    let _ = writeln!(
        s,
        "## Admissible limits\n\nJ_limit (the tables' value): the limit's commands replayed \
         through the study's sampling and actuator on the controllers' integration; own run: \
         the limit's frozen-mass RK4 at 1.25 ms; half step: the same realised schedule at \
         0.625 ms. {} limits, {cpu:.0} CPU s.\n\n| scenario | criterion | J_limit | own run | \
         half step | Δ half step % | travel mm (own) | loop |\n|---|---|---|---|---|---|---|---|",
        limits.len()
    );
    for l in limits {
        let hit = if l.end_stop_hit { " **HIT**" } else { "" };
        let _ = writeln!(
            s,
            "| {} | {} | {:.4} | {:.4} | {:.4} | {:+.2} | {:.1}{hit} ({:.1}) | {} |",
            l.scenario,
            l.criterion.name(),
            l.criterion_value,
            l.own_criterion_value,
            l.criterion_at_half_step,
            delta_percent(l.criterion_at_half_step, l.own_criterion_value),
            l.travel_m * 1e3,
            l.own_travel_m * 1e3,
            l.status
        );
    }
    s.push('\n');
}

/// One table: bump and CSV roads with the fraction, random roads with Δa_w and SEAT.
fn table(s: &mut String, title: &str, rows: &[&Row], with_limit: bool) {
    let (head, rule) = if with_limit {
        ("criterion | Δ % | fraction of limit", "---|---|---")
    } else {
        ("criterion | a_w m/s² | Δa_w % | SEAT", "---|---|---|---")
    };
    let _ = writeln!(
        s,
        "## {title}\n\n| scenario | criterion | controller | {head} | travel mm | step median / \
         p99 / max µs (CPU) | wall p99 µs |\n|---|---|---|{rule}|---|---|---|"
    );
    for r in rows {
        let values = if with_limit {
            format!(
                "{} | {:+.1} | {}",
                num(r.criterion_value, 4),
                r.delta_percent,
                num(r.fraction_of_limit, 3)
            )
        } else {
            format!(
                "{} | {:.4} | {:+.1} | {}",
                num(r.criterion_value, 4),
                r.a_w,
                r.delta_a_w_percent,
                num(r.seat_ratio, 3)
            )
        };
        let steps = r.step.map_or("–".into(), |t| {
            format!("{:.1} / {:.1} / {:.1}", t.median_us, t.p99_us, t.max_us)
        });
        let wall = r
            .step_wall
            .map_or("–".into(), |t| format!("{:.1}", t.p99_us));
        let hit = if r.end_stop_hit { " **HIT**" } else { "" };
        let name = match r.controller {
            Some(c) if c.is_upper_bound() => format!("{c} (upper bound)"),
            _ => r.name().to_string(),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {name} | {values} | {:.1}{hit} | {steps} | {wall} |",
            r.scenario.id,
            r.criterion.name(),
            r.travel_mm
        );
    }
    s.push('\n');
}

/// `control.csv`: the columns first, then the scenario's and the random roads'.
fn csv(study: &ControlStudy, rows: &[Row]) -> String {
    let mut s = String::from(
        "scenario,criterion,controller,criterion_value,delta_percent,fraction_of_limit,\
         travel_mm,end_stop_hit,control_period_ms,step_median_us,step_p99_us,step_max_us,\
         group,speed_kmh,upper_bound,a_w,delta_a_w_percent,seat_ratio,step_wall_median_us,\
         step_wall_p99_us,step_wall_max_us\n",
    );
    let opt = |v: f64| {
        if v.is_finite() {
            format!("{v}")
        } else {
            String::new()
        }
    };
    for r in rows {
        let (period, steps) = match r.step {
            Some(t) => (
                format!("{}", study.sampling.control_period_ms),
                format!("{},{},{}", t.median_us, t.p99_us, t.max_us),
            ),
            None => (String::new(), ",,".into()),
        };
        let wall = r.step_wall.map_or(",,".into(), |t| {
            format!("{},{},{}", t.median_us, t.p99_us, t.max_us)
        });
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{period},{steps},{},{},{},{},{},{},{wall}",
            r.scenario.id,
            r.criterion.name(),
            r.name(),
            opt(r.criterion_value),
            opt(r.delta_percent),
            opt(r.fraction_of_limit),
            r.travel_mm,
            r.end_stop_hit,
            serde_json::to_value(r.scenario.group)
                .ok()
                .and_then(|v| v.as_str().map(String::from))
                .unwrap_or_default(),
            r.scenario.speed_kmh,
            r.controller.is_some_and(|c| c.is_upper_bound()),
            opt(r.a_w),
            opt(r.delta_a_w_percent),
            opt(r.seat_ratio),
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::objective::{CriterionKind, Metrics};
    use crate::simulation::controlled::ComputeTimes;
    use crate::study::control::controllers::ControllerKind;
    use crate::study::control::results::ControllerOutcome;
    use crate::study::control::scenario::scenarios;

    fn outcome(controller: ControllerKind, j: f64, p99_us: f64) -> ControllerOutcome {
        ControllerOutcome {
            controller,
            criterion_value: j,
            metrics: Metrics {
                omega1: j,
                a_w: j / 100.0,
                ..Metrics::default()
            },
            seat_ratio: 0.5,
            travel_m: 0.08,
            end_stop_hit: true,
            step: ComputeTimes {
                median_us: 1.0,
                p99_us,
                max_us: 2.0 * p99_us,
            },
            step_wall: ComputeTimes {
                median_us: 1.5,
                p99_us: 3.0 * p99_us,
                max_us: 4.0 * p99_us,
            },
            periods: 600,
        }
    }

    /// The quick study's first scenario (smooth, 10 km/h: a design case) with a reference at
    /// 80, skyhook at 40, MPC at 30 and the limit at 20: fractions 2/3 and 5/6.
    #[test]
    fn fractions_targets_and_csv_columns_by_hand() {
        let mut study = ControlStudy::default_study(true).unwrap();
        study.controllers = vec![
            ControllerKind::Reference,
            ControllerKind::Skyhook,
            ControllerKind::Mpc,
        ];
        let scenario = scenarios(&study, &[])[0].clone();
        let run = RunResult {
            scenario: scenario.clone(),
            criterion: CriterionKind::Omega1,
            key: String::new(),
            window_s: (0.0, 3.0),
            outcomes: vec![
                outcome(ControllerKind::Reference, 80.0, 3.0),
                outcome(ControllerKind::Skyhook, 40.0, 3.0),
                outcome(ControllerKind::Mpc, 30.0, 6000.0),
            ],
            cpu_seconds: 0.0,
        };
        let limit = LimitResult {
            scenario: scenario.id.clone(),
            criterion: CriterionKind::Omega1,
            key: String::new(),
            criterion_value: 20.0,
            metrics: Metrics::default(),
            seat_ratio: 0.4,
            travel_m: 0.07,
            end_stop_hit: false,
            own_criterion_value: 20.0,
            own_travel_m: 0.07,
            criterion_at_half_step: 20.0,
            status: "converged".into(),
            cpu_seconds: 1.0,
        };
        let rows = rows(std::slice::from_ref(&run), std::slice::from_ref(&limit));
        assert_eq!(rows.len(), 4);
        let text = csv(&study, &rows);
        let mut lines = text.lines();
        assert!(lines.next().unwrap().starts_with(
            "scenario,criterion,controller,criterion_value,delta_percent,fraction_of_limit,\
             travel_mm,end_stop_hit,control_period_ms,step_median_us,step_p99_us,step_max_us"
        ));
        let mpc: Vec<&str> = lines.nth(2).unwrap().split(',').collect();
        assert_eq!(&mpc[..3], &[scenario.id.as_str(), "omega1", "mpc"]);
        assert!((mpc[5].parse::<f64>().unwrap() - 5.0 / 6.0).abs() < 1e-12);
        assert_eq!(mpc[4].parse::<f64>().unwrap(), -62.5);
        assert_eq!((mpc[7], mpc[8], mpc[10]), ("true", "5", "6000"));
        // The wall-clock statistics after the others: its p99 3 × the CPU p99 here.
        assert_eq!((mpc.len(), mpc[19]), (21, "18000"));
        let limit_row: Vec<&str> = text.lines().nth(4).unwrap().split(',').collect();
        assert_eq!(
            (limit_row[2], limit_row[5], limit_row[8]),
            ("limit", "1", "")
        );
        let md = markdown(&study, &rows, std::slice::from_ref(&limit));
        // 5/6 < 0.9 on the design case; the median 0.833 ≥ 0.8; MPC beats skyhook; its p99
        // 6000 µs exceeds T_c = 5000 µs.
        assert!(md.contains("| smooth omega1: 0.833 | **no** |"), "{md}");
        assert!(
            md.contains("| 0.833 over the 1 of 1 pairs with a limit | yes |"),
            "{md}"
        );
        assert!(md.contains("| everywhere | yes |"), "{md}");
        assert!(md.contains("| largest p99 6000 µs | **no** |"), "{md}");
        // Without the limit the pair has no fraction, and the median target is not met.
        let bare = super::rows(std::slice::from_ref(&run), &[]);
        let md_bare = markdown(&study, &bare, &[]);
        assert!(
            md_bare.contains("over the 0 of 1 pairs with a limit | **no** |"),
            "{md_bare}"
        );
        assert!(
            md.contains("| 20.0000 | 20.0000 | 20.0000 | +0.00 | 70.0 (70.0) | converged |"),
            "{md}"
        );
    }
}
