//! The seat test's outputs: `seat-test.md` (tolerance checks, SEAT per class × law for each
//! driver, every row, the recorded roads), `seat-test.csv` (one row per input × driver × law) and
//! the figures `seat_test_transmissibility.svg` and `seat_test_seat_values.svg`.

use std::fmt::Write as _;
use std::path::Path;

use super::{SeatTestOutcome, SeatTestRow};
use crate::figures::{write_svg, Figure, LegendCorner, Series, SeriesStyle};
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
    write_svg(
        &transmissibility_figure(outcome),
        &figures.join("seat_test_transmissibility.svg"),
    )?;
    write_svg(
        &seat_value_figure(outcome),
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
         SEAT = a_w(seat)/a_w(floor) (W_k); resonance and peak of the H1 transmissibility on \
         0.5 Hz … f_max; hits: entries into the end stops in the analysed record.\n",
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
        s.f_max_hz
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
    let _ = writeln!(
        t,
        "## Every run\n\n| input | driver kg | law | SEAT | resonance Hz | peak |H| | hits | max travel mm |\n|---|---|---|---|---|---|---|---|"
    );
    for r in &o.rows {
        let _ = writeln!(
            t,
            "| {} | {:.0} | {} | {:.3} | {:.2} | {:.3} | {} | {:.1} |",
            r.class,
            r.driver_mass_kg,
            r.controller,
            r.seat_value,
            r.resonance_hz,
            r.peak_transmissibility,
            r.end_stop_hits,
            r.max_travel_m * 1e3
        );
    }
    t
}

/// SEAT per input (rows) × law (columns) for one driver; the best law of each input in bold,
/// end-stop hits after the value.
fn seat_value_table(t: &mut String, rows: &[SeatTestRow], mass: f64) {
    let laws = laws(rows);
    let _ = writeln!(
        t,
        "## SEAT, driver {mass:.0} kg\n\n| input | {} |\n|---|{}",
        laws.join(" | "),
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
            .filter_map(|l| of(l).map(|r| r.seat_value))
            .fold(f64::INFINITY, f64::min);
        let cells: Vec<String> = laws
            .iter()
            .map(|l| match of(l) {
                None => "–".into(),
                Some(r) => {
                    let v = format!("{:.3}", r.seat_value);
                    let v = if r.seat_value == best {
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
         end_stop_hits,max_travel_m,floor_rms\n",
    );
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{}",
            r.class,
            r.standard,
            r.driver_mass_kg,
            r.controller,
            r.seat_value,
            r.resonance_hz,
            r.peak_transmissibility,
            r.end_stop_hits,
            r.max_travel_m,
            r.floor_rms
        );
    }
    s
}

/// |H(f)| of every law and driver on the figure class, with the passive analytic curves.
fn transmissibility_figure(o: &SeatTestOutcome) -> Figure {
    let mut fig = Figure::new(
        format!(
            "Seat transmissibility on the rig, input {}",
            o.settings.figure_class.name()
        ),
        "frequency f [Hz]",
        "transmissibility |a_seat / a_floor| [-]",
    );
    fig.x_range = Some((0.5, 20.0));
    for (i, c) in o.curves.iter().enumerate() {
        let style = if c.label.contains("analytic") {
            SeriesStyle::LineWithMarkers
        } else {
            SeriesStyle::Line
        };
        let points: Vec<(f64, f64)> = if c.label.contains("analytic") {
            c.points
                .iter()
                .step_by(10)
                .copied()
                .filter(|p| p.0 <= 20.0)
                .collect()
        } else {
            c.points.iter().copied().filter(|p| p.0 <= 20.0).collect()
        };
        fig.series
            .push(Series::new(c.label.clone(), points, style).with_colour(i));
    }
    fig
}

/// SEAT against the EM class index, one line per law and driver.
fn seat_value_figure(o: &SeatTestOutcome) -> Figure {
    let mut fig = Figure::new(
        "SEAT value per ISO 7096 input class",
        "input spectral class EM1 … EM9 [-]",
        "SEAT = a_w(seat) / a_w(floor) [-]",
    );
    fig.legend = LegendCorner::UpperLeft;
    let mut colour = 0;
    for &mass in &o.settings.driver_masses_kg {
        for law in laws(&o.rows) {
            let points: Vec<(f64, f64)> = o
                .rows
                .iter()
                .filter(|r| {
                    r.driver_mass_kg == mass && r.controller == law && r.standard == "ISO 7096"
                })
                .filter_map(|r| r.class[2..].parse::<f64>().ok().map(|i| (i, r.seat_value)))
                .collect();
            fig.series.push(
                Series::new(
                    format!("{law}, {mass:.0} kg"),
                    points,
                    SeriesStyle::LineWithMarkers,
                )
                .with_colour(colour),
            );
            colour += 1;
        }
    }
    fig
}
