//! The limit study's table (docs/design.md#8-criteria, #10-outputs): per bump × criterion, each
//! design's optimised criterion (full model), its ratio to the reference seat's, Δ on Ω_ref (paper
//! eq. 22), its share of the improvement the limit reaches, and the seat's largest relative travel;
//! `limit.md` adds the decoupled predictions and the limit's multi-fidelity rounds.

use std::fmt::Write as _;
use std::path::Path;

use crate::study::error::Result;

use super::cases::{CaseResult, DesignResult, ADMISSIBLE, LIMIT};
use crate::study::io::write_text_atomic;

/// The seat's end stops, ± m (the default of
/// docs/design.md#13-robustness-and-real-time-alternatives), for flagging travel.
pub const END_STOP_M: f64 = 0.075;

/// One table row's derived numbers.
pub struct Row<'c> {
    /// The design.
    pub design: &'c DesignResult,
    /// Criterion over the reference seat's.
    pub criterion_ratio: f64,
    /// Δ on Ω_ref, %.
    pub delta_percent: f64,
    /// (f_ref − f) / (f_ref − f_admissible): the share of the admissible limit's improvement.
    pub fraction_of_limit: f64,
    /// For the two limits: |f(h/2) − f(h)| / f(h), the criterion replayed at half the
    /// integration (output) step.
    pub half_step_shift: Option<f64>,
}

/// The rows of one case (reference first, the admissible limit last).
pub fn rows(case: &CaseResult) -> Vec<Row<'_>> {
    let reference = &case.designs[0];
    let limit = case.designs.last().expect("a case has designs");
    let span = reference.criterion - limit.criterion;
    case.designs
        .iter()
        .map(|d| Row {
            design: d,
            criterion_ratio: d.criterion / reference.criterion,
            delta_percent: 100.0 * (reference.metrics.omega_ref - d.metrics.omega_ref)
                / reference.metrics.omega_ref,
            fraction_of_limit: if span.abs() > 0.0 {
                (reference.criterion - d.criterion) / span
            } else {
                f64::NAN
            },
            half_step_shift: match d.design.as_str() {
                LIMIT => Some(shift(case.limit_at_half_step, d.criterion)),
                ADMISSIBLE => Some(case.admissible.resolution_shift()),
                _ => None,
            },
        })
        .collect()
}

/// |a − b| / |b|.
fn shift(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
}

/// The case's name, e.g. "smooth-omega1".
pub fn case_name(case: &CaseResult) -> String {
    format!("{}-{}", case.bump.name(), case.criterion.name())
}

/// limit.csv.
pub fn csv(cases: &[CaseResult]) -> String {
    let mut s = String::from(
        "case,design,criterion,criterion_ratio,delta_percent,fraction_of_limit,travel_mm,\
         half_step_shift_percent\n",
    );
    for case in cases {
        for r in rows(case) {
            let _ = writeln!(
                s,
                "{},{},{:.6},{:.6},{:.3},{:.4},{:.2},{}",
                case_name(case),
                csv_field(&r.design.design),
                r.design.criterion,
                r.criterion_ratio,
                r.delta_percent,
                r.fraction_of_limit,
                1e3 * r.design.travel_m,
                r.half_step_shift
                    .map_or(String::new(), |v| format!("{:.3}", 100.0 * v))
            );
        }
    }
    s
}

/// A CSV field, quoted when it holds a comma or a quote (RFC 4180).
fn csv_field(text: &str) -> String {
    if text.contains([',', '"']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// limit.md.
pub fn markdown(cases: &[CaseResult]) -> String {
    let mut s = String::from(
        "# The semi-active limit\n\n\
         Every value is a full-vehicle simulation's. Δ is on Ω_ref (docs/design.md#8-criteria). Two limits: \
         the unconstrained one (any c(t), d(t) on the limit's nodes, applied directly, travel \
         free) and the admissible one (commands every 5 ms through the controllers' 10 ms actuator \
         lag, travel within the ±75 mm end stops); the fraction of the limit is \
         (f_ref − f)/(f_ref − f_admissible) on the optimised criterion f, so a design that is \
         not held to the lag or the end stops can exceed 1. The \
         prediction on the reference floor is the seat-decoupled model driven by the floor \
         motion recorded under the reference seat (corrected there, docs/design.md#12-multi-fidelity-optimisation): its error \
         |pred − full|/full measures how much the design's own seat force changes the cabin \
         motion (the coupling the multi-fidelity loop removes). Travel is the seat's largest \
         |z − z(0)|; * marks travel beyond the ±75 mm end stops (docs/design.md#13-robustness-and-real-time-alternatives), which only the \
         admissible limit is constrained by. The half-step shift replays a limit at half the \
         integration (and output) step: how well its criterion is resolved.\n",
    );
    for case in cases {
        let _ = writeln!(s, "\n## {} ({:.0} s)\n", case_name(case), case.seconds);
        s.push_str(
            "| design | criterion | ratio | Δ Ω_ref % | fraction of admissible limit | travel mm | \
             half-step shift % | pred. on ref. floor | its error % | how |\n\
             |---|---|---|---|---|---|---|---|---|---|\n",
        );
        for r in rows(case) {
            let d = r.design;
            let (pred, err) = match d.predicted_at_reference_floor {
                Some(p) => (
                    format!("{p:.4}"),
                    format!("{:.2}", 100.0 * (p - d.criterion).abs() / d.criterion),
                ),
                None => ("–".into(), "–".into()),
            };
            let _ = writeln!(
                s,
                "| {} | {:.4} | {:.3} | {:.1} | {:.3} | {:.1}{} | {} | {} | {} | {} |",
                d.design,
                d.criterion,
                r.criterion_ratio,
                r.delta_percent,
                r.fraction_of_limit,
                1e3 * d.travel_m,
                if d.travel_m > END_STOP_M { "*" } else { "" },
                r.half_step_shift
                    .map_or("–".into(), |v| format!("{:.3}", 100.0 * v)),
                pred,
                err,
                d.source
            );
        }
        s.push_str(
            "\nThe unconstrained limit's multi-fidelity rounds (anchor: full criterion where the floor was \
             recorded; predicted: corrected decoupled model at the new schedule; full: its \
             replay):\n\n| round | anchor | predicted | full | decoupling error % | SCP \
             subproblems | kept |\n|---|---|---|---|---|---|---|\n",
        );
        for (i, r) in case.limit_rounds.iter().enumerate() {
            let _ = writeln!(
                s,
                "| {} | {:.4} | {:.4} | {:.4} | {:.2} | {} | {} |",
                i + 1,
                r.anchor,
                r.predicted,
                r.full,
                100.0 * r.decoupling_error,
                r.scp_iterations,
                if r.accepted { "yes" } else { "no" }
            );
        }
        s.push_str(
            "\nThe admissible limit's rounds (travel: the full model's at the new schedule):\n\n\
             | round | anchor | predicted | full | decoupling error % | travel mm | SCP \
             subproblems | kept |\n|---|---|---|---|---|---|---|---|\n",
        );
        for (i, r) in case.admissible.rounds.iter().enumerate() {
            let _ = writeln!(
                s,
                "| {} | {:.4} | {:.4} | {:.4} | {:.2} | {} | {} | {} |",
                i + 1,
                r.anchor,
                r.predicted,
                r.full,
                100.0 * r.decoupling_error,
                r.travel_m.map_or("–".into(), |t| format!("{:.1}", 1e3 * t)),
                r.scp_iterations,
                if r.accepted { "yes" } else { "no" }
            );
        }
        let _ = writeln!(
            s,
            "\nFirst-order measure at the admissible limit's last SCP point: {:.2e}.",
            case.admissible.criticality
        );
        let _ = writeln!(
            s,
            "\nFirst-order measure at the limit's last SCP point, (f − min m_r)/f over an ℓ∞ \
             ball of radius 1e-3: {:.2e}.",
            case.limit_criticality
        );
        let _ = writeln!(
            s,
            "The decoupled model's own error (uncorrected, on the floor motion recorded at the \
             same seat): {:.2} % at the reference seat, {:.2} % at the limit.",
            100.0 * case.model_error.0,
            100.0 * case.model_error.1
        );
    }
    s
}

/// Writes limit.md and limit.csv into `out`; returns their names.
pub fn write_tables(cases: &[CaseResult], out: &Path) -> Result<Vec<String>> {
    let provenance = crate::study::certify::provenance();
    write_text_atomic(&out.join("limit.md"), &(markdown(cases) + &provenance))?;
    write_text_atomic(&out.join("limit.csv"), &csv(cases))?;
    Ok(vec!["limit.md".into(), "limit.csv".into()])
}
