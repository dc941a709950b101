//! `seatopt.Case`: one case of the study (road, criterion, variable set;
//! docs/design.md#7-decision-variables-and-penalties to #8-criteria) as an objective for any Python
//! optimiser: bounds, start, names, the criterion with and without the exterior penalty (eq. 15),
//! the signal a(x), its Jacobian, the criterion's gradient, Ω_ref (eq. 22) and the cost spent.
//! Every call that simulates releases the GIL.

use std::path::PathBuf;

use numpy::ndarray::{Array2, ShapeBuilder};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::layer::{self, SeatCase};
use crate::to_py;

/// One case: `Case(bump, criterion, variables, vehicle=None, step=None, duration=None)`, built as
/// `study evaluate` builds it (the reference seat is simulated once, not counted as cost).
///
/// bump: "smooth", "sharp" or a CSV road profile; criterion: "omega1", "omega2" or
/// "omega-ref"; variables: "d1" (damping), "d2" (stiffness) or "d3" (both).
/// value, signal, jacobian, gradient, omega_ref and metrics need x inside the bounds;
/// penalised_value takes any finite x.
#[pyclass(frozen, module = "seatopt")]
pub struct Case {
    inner: SeatCase,
}

#[pymethods]
impl Case {
    #[new]
    #[pyo3(signature = (bump, criterion, variables, vehicle=None, step=None, duration=None))]
    fn new(
        py: Python<'_>,
        bump: &str,
        criterion: &str,
        variables: &str,
        vehicle: Option<PathBuf>,
        step: Option<f64>,
        duration: Option<f64>,
    ) -> PyResult<Self> {
        let settings = layer::manoeuvre_settings(step, duration);
        let inner = py
            .detach(|| SeatCase::new(vehicle, bump, criterion, variables, &settings))
            .map_err(to_py)?;
        Ok(Self { inner })
    }

    /// Number of decision variables.
    #[getter]
    fn dimension(&self) -> usize {
        self.inner.dimension()
    }

    /// (lower, upper) bounds as numpy arrays.
    #[getter]
    fn bounds<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        let (lo, hi) = self.inner.bounds();
        (PyArray1::from_vec(py, lo), PyArray1::from_vec(py, hi))
    }

    /// The reference seat (the protocol's first start).
    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.start())
    }

    /// The study's case id, e.g. "sharp-omega2-d3".
    #[getter]
    fn id(&self) -> String {
        self.inner.id().to_string()
    }

    /// Start `k` of a study with `starts` starts per case
    /// (docs/design.md#11-certified-optima-and-the-benchmark-protocol), as `compare-optimisers`
    /// starts its runs: 0 the reference seat, k ≥ 1 point k of the case's seeded Latin hypercube of
    /// `starts − 1` points.
    fn start_point<'py>(
        &self,
        py: Python<'py>,
        k: usize,
        starts: usize,
    ) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.start_point(k, starts))
    }

    /// Variable names (e.g. "d_0.20").
    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner.names()
    }

    /// Sample times of the signal, s.
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.times())
    }

    /// The road as given.
    #[getter]
    fn bump(&self) -> String {
        self.inner.spec().bump.clone()
    }

    /// The criterion's name.
    #[getter]
    fn criterion(&self) -> &'static str {
        self.inner.spec().criterion.name()
    }

    /// The variable set's name.
    #[getter]
    fn variables(&self) -> String {
        self.inner.spec().variables.to_string()
    }

    /// Unpenalised criterion at x.
    fn value(&self, py: Python<'_>, x: Vec<f64>) -> PyResult<f64> {
        py.detach(|| self.inner.value(&x)).map_err(to_py)
    }

    /// Criterion at x projected onto the box plus the exterior penalty of x (eq. 15).
    fn penalised_value(&self, py: Python<'_>, x: Vec<f64>) -> PyResult<f64> {
        py.detach(|| self.inner.penalised_value(&x)).map_err(to_py)
    }

    /// Sampled seat acceleration a(x), m/s², one value per time in `times`.
    fn signal<'py>(&self, py: Python<'py>, x: Vec<f64>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let a = py.detach(|| self.inner.signal(&x)).map_err(to_py)?;
        Ok(PyArray1::from_vec(py, a))
    }

    /// ∂a/∂x (samples × variables) by restarted forward differences.
    fn jacobian<'py>(&self, py: Python<'py>, x: Vec<f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (rows, cols, data) = py.detach(|| self.inner.jacobian(&x)).map_err(to_py)?;
        let array = Array2::from_shape_vec((rows, cols).f(), data)
            .map_err(|e| to_py(anyhow::anyhow!("Jacobian shape: {e}")))?;
        Ok(array.into_pyarray(py))
    }

    /// ∇_x of the criterion, Jᵀ ∇_a Ω with the dominant extrema frozen.
    fn gradient<'py>(&self, py: Python<'py>, x: Vec<f64>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let g = py.detach(|| self.inner.gradient(&x)).map_err(to_py)?;
        Ok(PyArray1::from_vec(py, g))
    }

    /// Ω_ref (eq. 22) at x.
    fn omega_ref(&self, py: Python<'_>, x: Vec<f64>) -> PyResult<f64> {
        py.detach(|| self.inner.omega_ref(&x)).map_err(to_py)
    }

    /// Every criterion at x (omega1, omega2, omega_ref, a_w, vdv, peak_acc, rms_acc).
    fn metrics<'py>(&self, py: Python<'py>, x: Vec<f64>) -> PyResult<Bound<'py, PyDict>> {
        let pairs = py.detach(|| self.inner.metrics(&x)).map_err(to_py)?;
        let out = PyDict::new(py);
        for (k, v) in pairs {
            out.set_item(k, v)?;
        }
        Ok(out)
    }

    /// {"simulation_equivalents", "cpu_seconds"} spent by this case so far.
    #[getter]
    fn cost<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = self.inner.cost();
        let out = PyDict::new(py);
        out.set_item("simulation_equivalents", c.simulation_equivalents)?;
        out.set_item("cpu_seconds", c.cpu_seconds)?;
        Ok(out)
    }

    fn __repr__(&self) -> String {
        let s = self.inner.spec();
        format!(
            "Case(bump={:?}, criterion={:?}, variables={:?})",
            s.bump,
            s.criterion.name(),
            s.variables.to_string()
        )
    }
}
