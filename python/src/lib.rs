//! The native part of the Python package `seatopt` (docs/design.md#14-python-and-cluster-runs):
//! `simulate` and `Case`, with numpy arrays in and out, library errors raised as
//! `seatopt.SeatoptError` carrying the CLI's messages, and the GIL released while a simulation
//! runs.

mod case;
mod layer;

use std::path::PathBuf;

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

pyo3::create_exception!(
    seatopt,
    SeatoptError,
    pyo3::exceptions::PyValueError,
    "Bad input or a failed simulation; the message is the one the `study` CLI prints."
);

/// Converts a library error into `SeatoptError` with the CLI's wording.
pub(crate) fn to_py(e: anyhow::Error) -> PyErr {
    SeatoptError::new_err(layer::error_text(&e))
}

/// One run of the paper's manoeuvre with a constant seat, as `study simulate` (without files).
///
/// Returns a dict with one numpy array per column of signals.csv (names with units, e.g.
/// "t_s", "seat_acc_mps2") and "criteria", a dict of the seat acceleration's criteria
/// (omega1, omega2, omega_ref, a_w, vdv, peak_acc, rms_acc), and "cpu_seconds".
#[pyfunction]
#[pyo3(signature = (bump="sharp", damping=None, stiffness=None, step=None, duration=None, vehicle=None))]
fn simulate<'py>(
    py: Python<'py>,
    bump: &str,
    damping: Option<f64>,
    stiffness: Option<f64>,
    step: Option<f64>,
    duration: Option<f64>,
    vehicle: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let settings = layer::manoeuvre_settings(step, duration);
    let bump = bump.to_owned();
    let sim = py
        .detach(|| layer::simulate(vehicle, &bump, damping, stiffness, &settings))
        .map_err(to_py)?;
    let out = PyDict::new(py);
    for (name, column) in sim.names.into_iter().zip(sim.columns) {
        out.set_item(name, PyArray1::from_vec(py, column))?;
    }
    let criteria = PyDict::new(py);
    for (name, v) in sim.criteria {
        criteria.set_item(name, v)?;
    }
    out.set_item("criteria", criteria)?;
    out.set_item("cpu_seconds", sim.cpu_seconds)?;
    Ok(out)
}

/// Checks that `text` is a run record (the "record" of a run file) that `study merge` reads;
/// raises SeatoptError naming what does not match.
#[pyfunction]
fn check_run_record(text: &str) -> PyResult<()> {
    layer::check_run_record(text).map_err(to_py)
}

/// Checks that `text` is a run file of `compare-optimisers` (its optimiser's name aside: the
/// study layer lists only the Rust methods); raises SeatoptError naming what does not match.
#[pyfunction]
fn check_run_file(text: &str) -> PyResult<()> {
    layer::check_run_file(text).map_err(to_py)
}

/// The study definition (the built-in paper study when `study` is None) as a JSON text.
#[pyfunction]
#[pyo3(signature = (study=None))]
fn study_definition(study: Option<PathBuf>) -> PyResult<String> {
    layer::study_definition(study).map_err(to_py)
}

/// The key that the study's run files carry at `budget` (None: the study's budget), with
/// the study's quick starts when `quick`; a run file is merged only with the runs of the
/// same key.
#[pyfunction]
#[pyo3(signature = (study=None, budget=None, quick=false))]
fn run_key(study: Option<PathBuf>, budget: Option<f64>, quick: bool) -> PyResult<String> {
    layer::run_key(study, budget, quick).map_err(to_py)
}

/// A learned policy (a `study train` policy file) on one bump case, run and scored as `study
/// control` runs it, beside the reference seat and skyhook (and the MPC with `with_mpc`).
///
/// Returns a dict by controller name of dicts with "criterion" (the value of `criterion`),
/// "travel_m" (the seat's largest travel) and "step_p99_us" (CPU per control period).
/// `folder` holds (or receives) the design sets in `designs/`; `quick` takes the quick control
/// study's designs (small budgets).
#[pyfunction]
#[pyo3(signature = (policy="studies/policy.json", bump="smooth", criterion="omega1", speed_kmh=10.0, with_mpc=false, quick=false, folder="results/policy-eval"))]
fn evaluate_policy<'py>(
    py: Python<'py>,
    policy: &str,
    bump: &str,
    criterion: &str,
    speed_kmh: f64,
    with_mpc: bool,
    quick: bool,
    folder: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let (bump, criterion) = (bump.to_owned(), criterion.to_owned());
    let (policy, folder) = (PathBuf::from(policy), PathBuf::from(folder));
    let rows = py
        .detach(|| {
            layer::evaluate_policy(
                policy,
                &bump,
                &criterion,
                speed_kmh,
                (with_mpc, quick),
                folder,
            )
        })
        .map_err(to_py)?;
    let out = PyDict::new(py);
    for (name, value, travel, p99) in rows {
        let row = PyDict::new(py);
        row.set_item("criterion", value)?;
        row.set_item("travel_m", travel)?;
        row.set_item("step_p99_us", p99)?;
        out.set_item(name, row)?;
    }
    Ok(out)
}

/// The module `seatopt._seatopt`.
#[pymodule]
fn _seatopt(m: &Bound<'_, PyModule>) -> PyResult<()> {
    seatopt::check_cpu().map_err(pyo3::exceptions::PyImportError::new_err)?;
    m.add("SeatoptError", m.py().get_type::<SeatoptError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(check_run_record, m)?)?;
    m.add_function(wrap_pyfunction!(study_definition, m)?)?;
    m.add_function(wrap_pyfunction!(run_key, m)?)?;
    m.add_function(wrap_pyfunction!(check_run_file, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate_policy, m)?)?;
    m.add_class::<case::Case>()?;
    Ok(())
}
