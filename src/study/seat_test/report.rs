//! The seat test's outputs: `seat-test.md` (tolerance checks, SEAT per class × law for each
//! driver, every row, the recorded roads), `seat-test.csv` (one row per input × driver × law) and
//! the figures `seat_test_transmissibility.svg` and `seat_test_seat_values.svg`.

use std::fmt::Write as _;
use std::path::Path;

use super::settings::ORACLES;
use super::{Curve, SeatTestOutcome, SeatTestRow};
use crate::figures::{write_svg_grid, Figure, LegendCorner, Series, SeriesStyle};
use crate::study::certify::commit;
use crate::study::error::Result;
use crate::study::io::write_text_atomic;

/// Writes the tables and figures into `out` (figures under `out/figures`); returns the names.
pub fn write_all(outcome: &SeatTestOutcome, command: &str, out: &Path) -> Result<Vec<String>> {
    write_text_atomic(&out.join("seat-test.md"), &markdown(outcome, command))?;
    write_text_atomic(&out.join("seat-test.csv"), &csv(&outcome.rows))?;
    let figures = out.join("figures");
    std::fs::create_dir_all(&figures).map_err(crate::study::error::StudyError::io(
        "cannot create",
        &figures,
    ))?;
    let panels = outcome.settings.driver_masses_kg.len().max(1);
    write_svg_grid(
        &transmissibility_figure(outcome),
        panels,
        &figures.join("seat_test_transmissibility.svg"),
    )?;
    write_svg_grid(
        &seat_value_figure(outcome),
        panels,
        &figures.join("seat_test_seat_values.svg"),
    )?;
    Ok(vec![
        "seat-test.md".into(),
        "seat-test.csv".into(),
        "figures/seat_test_transmissibility.svg".into(),
        "figures/seat_test_seat_values.svg".into(),
    ])
}

/// The laws in the order the rows first name them.
fn laws(rows: &[SeatTestRow]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for r in rows {
        if !out.contains(&r.controller) {
            out.push(r.controller.clone());
        }
    }
    out
}

fn markdown(o: &SeatTestOutcome, command: &str) -> String {
    let s = &o.settings;
    let mut t = String::new();
    let _ = writeln!(
        t,
        "# Seat test rig\n\nWritten by `{command}` at commit {}. The seat alone on a vertical \
         shaker: suspended mass {} kg + driver, c₀ = {:.0} N/m, d₀ = {:.0} N·s/m; skyhook g = {:.0}, \
         groundhook g = {:.0}, hybrid g = ({:.0}, {:.0}) N·s/m, d in [{}, {}]; end stops ±{} mm \
         ({:.0} N/m + {:.0e} N/m³). Inputs: periodic random-phase multisines to each class's PSD \
         ({} steps of {} s per period, {} analysed after one of warm-up, lines to {} Hz). \
         Every controller is called every {} ms (T_c) and realised through the actuator lag \
         τ = {} ms; the receding-horizon MPCs run on periods of {} steps. `mpc` forecasts the \
         floor from the measured floor alone (AR({}) fitted by RLS); the oracles (†: \
         `mpc-oracle`, `lqr-preview-oracle`) are handed the drive signal ahead — upper bounds, \
         not causal controllers, and never bold. SEAT = a_w(seat)/a_w(floor) (W_k); resonance \
         and peak of the H1 transmissibility on 0.5 Hz … f_max; hits: entries into the end \
         stops in the analysed record.\n",
        commit(),
        s.seat_frame_mass_kg,
        s.stiffness,
        s.damping,
        s.sky_gain,
        s.ground_gain,
        s.hybrid_gains.0,
        s.hybrid_gains.1,
        s.damping_bounds.0,
        s.damping_bounds.1,
        s.end_stop_travel_m * 1e3,
        s.end_stop_stiffness,
        s.end_stop_progressive,
        s.period_steps,
        s.step_s,
        s.periods,
        s.f_max_hz,
        s.control_period() * 1e3,
        s.actuator_lag_s * 1e3,
        s.mpc_period_steps.unwrap_or(s.period_steps),
        s.forecast_order,
    );
    let _ = writeln!(
        t,
        "## Generated inputs against the tolerance bands (G ± 10 % of the peak)\n\n| class | \
         target r.m.s. m/s² | generated r.m.s. m/s² | worst |G_Welch − G| / band | inside |\n|---|---|---|---|---|"
    );
    for c in &o.tolerance {
        let _ = writeln!(
            t,
            "| {} | {:.3} | {:.3} | {:.2e} | {} |",
            c.class,
            c.rms.0,
            c.rms.1,
            c.worst_deviation,
            if c.within { "yes" } else { "**no**" }
        );
    }
    t.push('\n');
    for &mass in &s.driver_masses_kg {
        seat_value_table(&mut t, &o.rows, mass);
    }
    compute_table(&mut t, &o.rows);
    let _ = writeln!(
        t,
        "## Every run\n\n| input | driver kg | controller | SEAT | resonance Hz | peak |H| | hits | \
         max travel mm | CPU µs per call median / p99 | wall p99 µs |\n|---|---|---|---|---|---|---|---|---|---|"
    );
    for r in &o.rows {
        let _ = writeln!(
            t,
            "| {} | {:.0} | {} | {:.3} | {:.2} | {:.3} | {} | {:.1} | {:.1} / {:.1} | {:.0} |",
            r.class,
            r.driver_mass_kg,
            r.controller,
            r.seat_value,
            r.resonance_hz,
            r.peak_transmissibility,
            r.end_stop_hits,
            r.max_travel_m * 1e3,
            r.step_median_us,
            r.step_p99_us,
            r.step_wall_p99_us
        );
    }
    t
}

/// A controller's name as a table heads it: the oracles marked †.
fn heading(name: &str) -> String {
    if ORACLES.contains(&name) {
        format!("{name} †")
    } else {
        name.to_string()
    }
}

/// Per controller: the median of its runs' median CPU time per call, the largest CPU p99 and
/// the largest wall-time p99.
fn compute_table(t: &mut String, rows: &[SeatTestRow]) {
    let _ = writeln!(
        t,
        "## Compute per call (thread CPU time; all runs in parallel on this machine)\n\n| \
         controller | median of the runs' medians µs | largest p99 µs | largest wall p99 µs \
         |\n|---|---|---|---|"
    );
    for name in laws(rows) {
        let mut medians: Vec<f64> = rows
            .iter()
            .filter(|r| r.controller == name)
            .map(|r| r.step_median_us)
            .collect();
        medians.sort_by(f64::total_cmp);
        let p99 = rows
            .iter()
            .filter(|r| r.controller == name)
            .fold(0.0, |m: f64, r| m.max(r.step_p99_us));
        let wall = rows
            .iter()
            .filter(|r| r.controller == name)
            .fold(0.0, |m: f64, r| m.max(r.step_wall_p99_us));
        let median = medians.get(medians.len() / 2).copied().unwrap_or(0.0);
        let _ = writeln!(
            t,
            "| {} | {median:.1} | {p99:.1} | {wall:.0} |",
            heading(&name)
        );
    }
    t.push('\n');
}

/// SEAT per input (rows) × controller (columns) for one driver; the best causal controller of
/// each input in bold (the oracles, marked †, are upper bounds and never bold), end-stop hits
/// after the value.
fn seat_value_table(t: &mut String, rows: &[SeatTestRow], mass: f64) {
    let laws = laws(rows);
    let headings: Vec<String> = laws.iter().map(|l| heading(l)).collect();
    let _ = writeln!(
        t,
        "## SEAT, driver {mass:.0} kg\n\n| input | {} |\n|---|{}",
        headings.join(" | "),
        "---|".repeat(laws.len())
    );
    let mut inputs: Vec<&str> = Vec::new();
    for r in rows.iter().filter(|r| r.driver_mass_kg == mass) {
        if !inputs.contains(&r.class.as_str()) {
            inputs.push(&r.class);
        }
    }
    for input in inputs {
        let of = |law: &str| {
            rows.iter()
                .find(|r| r.class == input && r.driver_mass_kg == mass && r.controller == law)
        };
        let best = laws
            .iter()
            .filter(|l| !ORACLES.contains(&l.as_str()))
            .filter_map(|l| of(l).map(|r| r.seat_value))
            .fold(f64::INFINITY, f64::min);
        let cells: Vec<String> = laws
            .iter()
            .map(|l| match of(l) {
                None => "–".into(),
                Some(r) => {
                    let v = format!("{:.3}", r.seat_value);
                    let v = if r.seat_value == best && !ORACLES.contains(&l.as_str()) {
                        format!("**{v}**")
                    } else {
                        v
                    };
                    if r.end_stop_hits > 0 {
                        format!("{v} ({} hits)", r.end_stop_hits)
                    } else {
                        v
                    }
                }
            })
            .collect();
        let _ = writeln!(t, "| {input} | {} |", cells.join(" | "));
    }
    t.push('\n');
}

fn csv(rows: &[SeatTestRow]) -> String {
    let mut s = String::from(
        "class,standard,driver_mass_kg,controller,seat_value,resonance_hz,peak_transmissibility,\
         end_stop_hits,max_travel_m,floor_rms,step_median_us,step_p99_us,step_wall_p99_us\n",
    );
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.class,
            r.standard,
            r.driver_mass_kg,
            r.controller,
            r.seat_value,
            r.resonance_hz,
            r.peak_transmissibility,
            r.end_stop_hits,
            r.max_travel_m,
            r.floor_rms,
            r.step_median_us,
            r.step_p99_us,
            r.step_wall_p99_us
        );
    }
    s
}

/// |H(f)| of every controller on the figure class, one panel per driver, with the passive
/// analytic curve (markers); each controller keeps its colour across the panels.
fn transmissibility_figure(o: &SeatTestOutcome) -> Vec<Figure> {
    let names = laws(&o.rows);
    let colour = |c: &Curve| {
        names
            .iter()
            .position(|n| c.controller == *n)
            .unwrap_or(names.len())
    };
    o.settings
        .driver_masses_kg
        .iter()
        .map(|&mass| {
            let mut fig = Figure::new(
                format!(
                    "Transmissibility on the rig, input {}, driver {mass:.0} kg",
                    o.settings.figure_class.name()
                ),
                "frequency f [Hz]",
                "transmissibility |a_seat / a_floor| [-]",
            );
            fig.x_range = Some((0.5, 20.0));
            for c in o.curves.iter().filter(|c| c.driver_mass_kg == mass) {
                let analytic = c.label.contains("analytic");
                let points: Vec<(f64, f64)> = c
                    .points
                    .iter()
                    .step_by(if analytic { 10 } else { 1 })
                    .copied()
                    .filter(|p| p.0 <= 20.0)
                    .collect();
                let style = if analytic {
                    SeriesStyle::Markers
                } else {
                    SeriesStyle::Line
                };
                fig.series
                    .push(Series::new(c.label.clone(), points, style).with_colour(colour(c)));
            }
            fig
        })
        .collect()
}

/// SEAT against the EM class index, one panel per driver, one line per controller; the y axis
/// from 0 to 1.6 times the largest value, so that the legend (upper left, a third of the
/// height with eight entries) covers no point.
fn seat_value_figure(o: &SeatTestOutcome) -> Vec<Figure> {
    let top = o
        .rows
        .iter()
        .filter(|r| r.standard == "ISO 7096")
        .fold(0.0, |m: f64, r| m.max(r.seat_value));
    o.settings
        .driver_masses_kg
        .iter()
        .map(|&mass| {
            let mut fig = Figure::new(
                format!("SEAT per ISO 7096 input class, driver {mass:.0} kg"),
                "input spectral class EM1 … EM9 [-]",
                "SEAT = a_w(seat) / a_w(floor) [-]",
            );
            fig.legend = LegendCorner::UpperLeft;
            if top > 0.0 {
                fig.y_range = Some((0.0, 1.6 * top));
            }
            for (colour, law) in laws(&o.rows).into_iter().enumerate() {
                let points: Vec<(f64, f64)> = o
                    .rows
                    .iter()
                    .filter(|r| {
                        r.driver_mass_kg == mass && r.controller == law && r.standard == "ISO 7096"
                    })
                    .filter_map(|r| r.class[2..].parse::<f64>().ok().map(|i| (i, r.seat_value)))
                    .collect();
                fig.series.push(
                    Series::new(heading(&law), points, SeriesStyle::LineWithMarkers)
                        .with_colour(colour),
                );
            }
            fig
        })
        .collect()
}
