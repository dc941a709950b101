//! Tables of the robustness study (docs/design.md#13-robustness-and-real-time-alternatives):
//! `robustness.md` (designs, then one table per scenario group with Ω_ref, Ω2, a_w, VDV, ISO 2631-5
//! S_ed, SEAT, peak and seat travel, end-stop hits flagged) and `robustness.csv` (one row per
//! scenario and design), plus the figures.

use std::fmt::Write as _;
use std::path::Path;

use crate::study::error::Result;

use super::definition::{Design, RobustnessStudy};
use super::designs::DesignSet;
use super::plots::write_figures;
use super::scenario::{Group, Outcome, ScenarioResult};
use crate::study::io::write_text_atomic;

/// Change of `value` against `reference`, %.
pub fn change_percent(value: f64, reference: f64) -> f64 {
    100.0 * (value - reference) / reference
}

/// The reference design's outcome of a scenario.
pub fn reference_outcome(r: &ScenarioResult) -> Option<&Outcome> {
    r.outcomes.iter().find(|o| o.design == Design::Reference)
}

/// Writes the tables and figures; returns the file names.
pub fn write_all(
    study: &RobustnessStudy,
    designs: &[DesignSet],
    results: &[ScenarioResult],
    out: &Path,
) -> Result<Vec<String>> {
    write_text_atomic(
        &out.join("robustness.md"),
        &markdown(study, designs, results),
    )?;
    write_text_atomic(&out.join("robustness.csv"), &csv(results))?;
    let mut names = vec!["robustness.md".to_string(), "robustness.csv".to_string()];
    names.extend(write_figures(study, results, &out.join("figures"))?);
    Ok(names)
}

fn markdown(study: &RobustnessStudy, designs: &[DesignSet], results: &[ScenarioResult]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Robustness of the optimised seats\n\nDesigns optimised for {} at {} km/h \
         (bump 1 m ahead, driver {} kg); end stops ±{} mm. Δ: change against the reference \
         seat in the same scenario. **HIT**: the seat travel exceeds the end stops.\n",
        study.criterion.name(),
        study.design_speed_kmh,
        study.nominal_driver_mass_kg,
        study.end_stop_m * 1e3
    );
    for set in designs {
        design_section(&mut s, study, set);
    }
    for (group, title) in [
        (Group::Speed, "Speed"),
        (Group::Arrival, "Bump arrival time"),
        (Group::Height, "Bump height"),
        (Group::Driver, "Driver mass"),
        (Group::RandomRoad, "ISO 8608 random roads"),
    ] {
        let rows: Vec<&ScenarioResult> = results
            .iter()
            .filter(|r| r.scenario.group == group)
            .collect();
        if !rows.is_empty() {
            scenario_table(&mut s, title, &rows);
        }
    }
    s
}

/// The section of one design set: the optimised parameters, then each design's criterion on
/// the design case.
fn design_section(s: &mut String, study: &RobustnessStudy, set: &DesignSet) {
    let _ = writeln!(s, "## Designs, {} bump\n", set.bump.name());
    let _ = writeln!(
        s,
        "passive optimum c = {:.0} N/m, d = {:.0} N·s/m; skyhook g = {:.0}; groundhook g = \
         {:.0}; hybrid g_sky = {:.0}, g_ground = {:.0} N·s/m; time schedule: {}; \
         optimisation {:.1} CPU s.\n",
        set.passive.0,
        set.passive.1,
        set.skyhook,
        set.groundhook,
        set.hybrid.0,
        set.hybrid.1,
        set.schedule_source,
        set.cpu_seconds
    );
    let _ = writeln!(
        s,
        "| design | {} on the design case |\n|---|---|",
        study.criterion.name()
    );
    for (d, v) in &set.criterion_on_design_case {
        let _ = writeln!(s, "| {d} | {v:.4} |");
    }
    s.push('\n');
}

/// The table of one scenario group: every design's metrics and their change Δ against the
/// reference seat in the same scenario, end-stop hits flagged.
fn scenario_table(s: &mut String, title: &str, rows: &[&ScenarioResult]) {
    let _ = writeln!(
        s,
        "## {title}\n\n| scenario | design | Ω_ref | ΔΩ_ref % | Ω2 | a_w m/s² | Δa_w % | VDV | \
         S_ed MPa | SEAT | peak m/s² | travel mm |\n|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for r in rows {
        let reference = reference_outcome(r);
        for o in &r.outcomes {
            let m = &o.metrics;
            let (dr, da) = reference.map_or((f64::NAN, f64::NAN), |x| {
                (
                    change_percent(m.omega_ref, x.metrics.omega_ref),
                    change_percent(m.a_w, x.metrics.a_w),
                )
            });
            let flag = if o.end_stop_hit { " **HIT**" } else { "" };
            let _ = writeln!(
                s,
                "| {} | {} | {:.3} | {dr:+.1} | {:.4} | {:.3} | {da:+.1} | {:.3} | {:.4} | {:.3} | {:.2} | {:.1}{flag} |",
                r.scenario.id,
                o.design,
                m.omega_ref,
                m.omega2,
                m.a_w,
                m.vdv,
                m.s_ed,
                o.seat_value.unwrap_or(f64::NAN),
                m.peak_acc,
                o.travel_m * 1e3
            );
        }
    }
    s.push('\n');
}

fn csv(results: &[ScenarioResult]) -> String {
    let mut s = String::from(
        "scenario,group,bump,speed_kmh,arrival_shift_s,height_factor,driver_mass_kg,road_class,\
         design,omega_ref,omega2,a_w,vdv,peak_acc,travel_m,end_stop_hit,d_omega_ref_pct,d_a_w_pct,\
         s_ed_mpa,seat_value\n",
    );
    for r in results {
        let sc = &r.scenario;
        let reference = reference_outcome(r);
        for o in &r.outcomes {
            let m = &o.metrics;
            let (dr, da) = reference.map_or((f64::NAN, f64::NAN), |x| {
                (
                    change_percent(m.omega_ref, x.metrics.omega_ref),
                    change_percent(m.a_w, x.metrics.a_w),
                )
            });
            let _ = writeln!(
                s,
                "{},{:?},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{dr:.4},{da:.4},{},{}",
                sc.id,
                sc.group,
                sc.bump.map_or("", |b| b.name()),
                sc.speed_kmh,
                sc.arrival_shift_s,
                sc.height_factor,
                sc.driver_mass_kg,
                sc.road_class.map_or("", |c| c.name()),
                o.design,
                m.omega_ref,
                m.omega2,
                m.a_w,
                m.vdv,
                m.peak_acc,
                o.travel_m,
                o.end_stop_hit,
                m.s_ed,
                o.seat_value.map_or(String::new(), |v| v.to_string())
            );
        }
    }
    s
}
