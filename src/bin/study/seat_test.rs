//! `study seat-test`: its arguments and what it prints; the rig, the inputs and the outputs are
//! the library's (`seatopt::study::seat_test`).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use seatopt::study::seat_test::spectra::TestClass;
use seatopt::study::seat_test::{run, write_all, SeatTestSettings};

/// Arguments of `study seat-test`.
#[derive(Args)]
pub struct SeatTestArgs {
    /// Short signals (10.2 s periods, the MPCs' 1.28 s; one analysed) and the smooth bump alone (tests)
    #[arg(long)]
    pub quick: bool,
    /// Only these classes, comma-separated as the standards write them (EM6,IT2,AG1); default all
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub classes: Vec<String>,
    /// Leave out the cabin-floor motions recorded on the study roads
    #[arg(long)]
    pub no_roads: bool,
    /// Passive stiffness c₀ of the seat, N/m (default 9e4, the reference seat)
    #[arg(long, value_name = "N/m")]
    pub stiffness: Option<f64>,
    /// Passive damping d₀ of the seat, N·s/m (default 1500, the reference seat)
    #[arg(long, value_name = "N*s/m")]
    pub damping: Option<f64>,
    /// Only these controllers, comma-separated (passive, skyhook, groundhook, hybrid,
    /// lqr-clipped, mpc, mpc-oracle, lqr-preview-oracle); default all
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub controllers: Vec<String>,
    /// Rig steps per period of the test signals (a power of two; default 16384, --quick 4096)
    #[arg(long, value_name = "N")]
    pub period_steps: Option<usize>,
    /// Rig steps per period of the MPCs' signals (a power of two; default 8192, --quick 512)
    #[arg(long, value_name = "N")]
    pub mpc_period_steps: Option<usize>,
    /// Results folder (seat-test.md, seat-test.csv, figures/)
    #[arg(long, value_name = "DIR", default_value = "results/seat-test")]
    pub out: PathBuf,
}

impl SeatTestArgs {
    /// Runs the seat test and prints the SEAT values and what it wrote.
    pub fn run(&self) -> Result<()> {
        let mut settings = if self.quick {
            SeatTestSettings::quick()
        } else {
            SeatTestSettings::default()
        };
        if !self.classes.is_empty() {
            settings.classes = self
                .classes
                .iter()
                .map(|c| {
                    TestClass::parse(c).ok_or_else(|| {
                        anyhow::anyhow!(
                            "--classes: unknown class {c:?} (EM1–EM9, IT1–IT4, AG1–AG3)"
                        )
                    })
                })
                .collect::<Result<_>>()?;
        }
        if !self.controllers.is_empty() {
            settings.controllers = self.controllers.clone();
        }
        settings.period_steps = self.period_steps.unwrap_or(settings.period_steps);
        if self.mpc_period_steps.is_some() {
            settings.mpc_period_steps = self.mpc_period_steps;
        }
        settings.roads = !self.no_roads;
        settings.stiffness = self.stiffness.unwrap_or(settings.stiffness);
        settings.damping = self.damping.unwrap_or(settings.damping);
        let outcome = run(&settings)?;
        let outside: Vec<&str> = outcome
            .tolerance
            .iter()
            .filter(|c| !c.within)
            .map(|c| c.class.as_str())
            .collect();
        if !outside.is_empty() {
            println!(
                "inputs outside their tolerance band: {}",
                outside.join(", ")
            );
        }
        for r in &outcome.rows {
            println!(
                "{:<12} {:>4.0} kg {:<18} SEAT {:.3}  resonance {:>5.2} Hz  peak {:.3}  hits {}",
                r.class,
                r.driver_mass_kg,
                r.controller,
                r.seat_value,
                r.resonance_hz,
                r.peak_transmissibility,
                r.end_stop_hits
            );
        }
        let command = std::env::args().collect::<Vec<_>>().join(" ");
        std::fs::create_dir_all(&self.out)?;
        for name in write_all(&outcome, &command, &self.out)? {
            println!("wrote {}", self.out.join(name).display());
        }
        Ok(())
    }
}
