//! Writes figures/decoupled_seat_sharp.svg (docs/design.md#12-multi-fidelity-optimisation): the
//! coupled seat acceleration of the full truck beside the 1-DOF seat on the floor motion recorded
//! by the same run, at the reference seat and at a soft schedule, and the soft seat on the
//! reference run's floor (what the decoupling leaves out: the seat's reaction on the cabin). Prints
//! the RMS errors.
//!
//! `cargo run --release --example decoupled_seat_figure [OUT.svg]`

use std::path::PathBuf;

use seatopt::figures::{write_svg_grid, Figure, Series, SeriesStyle};
use seatopt::model::Model;
use seatopt::objective::variables::{VariableSet, VariableSettings};
use seatopt::objective::{
    CriterionKind, DecoupledObjective, Objective, SeatObjective, SeatObjectiveSettings,
};
use seatopt::simulation::decoupled_seat::SeatOutput;
use seatopt::simulation::manoeuvre::{Manoeuvre, ManoeuvreSettings};
use seatopt::simulation::road::{Bump, Road};

fn rms(a: &[f64]) -> f64 {
    (a.iter().map(|v| v * v).sum::<f64>() / a.len() as f64).sqrt()
}

fn series(label: &str, t: &[f64], a: &[f64]) -> Series {
    let points = t.iter().zip(a).map(|(t, a)| (*t, *a)).collect();
    Series::new(label, points, SeriesStyle::Line)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args().nth(1).map_or_else(
        || PathBuf::from("figures/decoupled_seat_sharp.svg"),
        PathBuf::from,
    );
    let model = Model::default_vehicle();
    let road = Road::Bump(Bump::Sharp);
    let m = Manoeuvre::new(&model, &road, &ManoeuvreSettings::default())?;
    let settings = SeatObjectiveSettings::new(
        CriterionKind::Omega2,
        VariableSettings::new(VariableSet::D3),
    );
    let obj = SeatObjective::new(&m, settings)?;
    let t: Vec<f64> = (0..=m.grid.steps).map(|k| m.grid.time(k)).collect();
    let reference = obj.start();
    let soft: Vec<f64> = (0..30)
        .map(|j| {
            if j < 15 {
                300.0 + 50.0 * j as f64
            } else {
                2.0e4 + 2.0e3 * (j - 15) as f64
            }
        })
        .collect();
    let decoupled = |anchor: &[f64], x: &[f64]| -> Result<Vec<f64>, Box<dyn std::error::Error>> {
        let low = DecoupledObjective::at(&obj, anchor).ok_or("seat cannot be decoupled")??;
        let seat = low.seat();
        let schedule = obj.variables().schedule(x)?;
        Ok(seat
            .simulate(&schedule, SeatOutput::Absolute, 0, seat.initial)
            .signal)
    };
    let mut figs = Vec::new();
    for (name, x) in [("reference seat", &reference), ("soft schedule", &soft)] {
        let full = obj.signal(x)?.values;
        let low = decoupled(x, x)?;
        let error: Vec<f64> = low
            .iter()
            .zip(&full)
            .map(|(l, f)| 100.0 * (l - f))
            .collect();
        println!(
            "{name}: relative RMS error {:.3e}",
            rms(&error) / 100.0 / rms(&full)
        );
        let mut fig = Figure {
            title: format!("Sharp bump, {name}: coupled vs decoupled seat"),
            x_label: "time t [s]".into(),
            y_label: "seat acceleration [m/s²]".into(),
            ..Figure::default()
        };
        fig.series.push(series("full truck (coupled)", &t, &full));
        fig.series
            .push(series("1-DOF seat on this run's floor", &t, &low));
        fig.series.push(series("difference × 100", &t, &error));
        if x == &soft {
            let other = decoupled(&reference, x)?;
            let gap: Vec<f64> = other.iter().zip(&full).map(|(l, f)| l - f).collect();
            println!(
                "soft seat on the reference floor: relative RMS {:.3e}",
                rms(&gap) / rms(&full)
            );
            fig.series.push(series(
                "1-DOF seat on the reference run's floor",
                &t,
                &other,
            ));
        }
        // Room above the data for the legend, one line per series: the difference spikes
        // where the rear tyres meet the bump's corner, under the upper right corner.
        fig.leave_room_for_legend(0.07, 0.0);
        figs.push(fig);
    }
    write_svg_grid(&figs, 1, &out)?;
    println!("wrote {}", out.display());
    Ok(())
}
