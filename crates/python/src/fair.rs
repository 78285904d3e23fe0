//! `fair`: the flows of `quadfit fair` on arrays, with a per-step Python callback.
//!
//! The options are those of `quadfit fair` (`crates/cli/src/fair.rs`) under the same names,
//! less the file options (`-o`, `--log`, `--every`/`--frames`, `--force`: the result, the log
//! and the callback replace them), `--repair` (it may add vertices, which an array API
//! would have to return as new faces; repair files with the CLI) and `--weld` (it removes
//! vertices and faces; `np.unique(V, axis=0, return_inverse=True)` welds arrays). Each step
//! runs with the GIL released; between steps the callback (if any) gets `(step, V,
//! observation)` and pending signals are checked (Ctrl-C raises `KeyboardInterrupt`).

use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict};
use quadfit_flows::minimizing::ModelPreconditioner;
use quadfit_flows::{
    FixBoundary, Flow, FlowKind, FlowOptions, Observation, Preserve, SolverKind, Stepping,
};

use crate::arrays::rows3;
use crate::guard::detached;
use crate::input::{self, choice};

/// The flow named `flow`; `spontaneous_curvature` is for (and needed by) `"helfrich"`.
fn kind(flow: &str, spontaneous_curvature: Option<f64>) -> PyResult<FlowKind> {
    let base = choice(
        "flow",
        flow,
        &[
            ("mcf", Some(FlowKind::MeanCurvature)),
            ("surface-diffusion", Some(FlowKind::SurfaceDiffusion)),
            ("willmore", Some(FlowKind::Willmore)),
            ("helfrich", None),
            ("total-curvature", Some(FlowKind::TotalCurvature)),
        ],
    )?;
    match (base, spontaneous_curvature) {
        (None, Some(c)) if c.is_finite() => Ok(FlowKind::Helfrich {
            spontaneous_curvature: c,
        }),
        (None, _) => Err(PyValueError::new_err(
            "flow=\"helfrich\" needs a finite spontaneous_curvature",
        )),
        (Some(_), Some(_)) => Err(PyValueError::new_err(
            "spontaneous_curvature is for flow=\"helfrich\"",
        )),
        (Some(k), None) => Ok(k),
    }
}

/// The run options of [`fair`], as given from Python.
struct FairArgs<'a> {
    flow: &'a str,
    dt: f64,
    relative_dt: bool,
    spontaneous_curvature: Option<f64>,
    stepping: &'a str,
    redistribution: bool,
    fix_boundary: &'a str,
    preserve: Option<&'a str>,
    adaptive: bool,
    energy_tolerance: f64,
    scheme: Option<&'a str>,
    roughness_penalty: Option<f64>,
    solver: &'a str,
    preconditioner: &'a str,
    model_refresh: i64,
}

impl FairArgs<'_> {
    /// The flow options for a mesh of area `area` (`relative_dt` as in `quadfit fair
    /// --relative-dt`: `τ = dt·(A/4π)` for mcf, `dt·(A/4π)²` for the fourth-order flows).
    fn options(&self, area: f64) -> PyResult<FlowOptions> {
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(PyValueError::new_err(format!(
                "dt must be a positive finite number; got {}",
                self.dt
            )));
        }
        if self.energy_tolerance.is_nan() || self.energy_tolerance < 0.0 {
            return Err(PyValueError::new_err(format!(
                "energy_tolerance must be a non-negative number; got {}",
                self.energy_tolerance
            )));
        }
        let kind = kind(self.flow, self.spontaneous_curvature)?;
        let scale = area / (4.0 * std::f64::consts::PI);
        let tau = match (self.relative_dt, kind.is_fourth_order()) {
            (false, _) => self.dt,
            (true, false) => self.dt * scale,
            (true, true) => self.dt * scale * scale,
        };
        let mut o = FlowOptions::new(kind, tau);
        o.stepping = choice(
            "stepping",
            self.stepping,
            &[
                ("energy", Stepping::Energy),
                ("semi-implicit", Stepping::SemiImplicit),
            ],
        )?;
        if !self.redistribution {
            o.redistribution = None;
        }
        o.fix_boundary = choice(
            "fix_boundary",
            self.fix_boundary,
            &[
                ("none", FixBoundary::None),
                ("c0", FixBoundary::C0),
                ("c1", FixBoundary::C1),
            ],
        )?;
        o.preserve = self
            .preserve
            .map(|p| {
                choice(
                    "preserve",
                    p,
                    &[("volume", Preserve::Volume), ("area", Preserve::Area)],
                )
            })
            .transpose()?;
        o.adaptive = self.adaptive;
        o.energy_tolerance = self.energy_tolerance;
        if let Some(name) = self.scheme {
            o.fit = o.fit.with_scheme(input::scheme(name)?);
        }
        if let Some(beta) = self.roughness_penalty {
            if !(beta.is_finite() && beta >= 0.0) {
                return Err(PyValueError::new_err(format!(
                    "roughness_penalty must be a finite non-negative number; got {beta}"
                )));
            }
            o.roughness_penalty = beta;
        }
        o.solver = choice(
            "solver",
            self.solver,
            &[
                ("auto", None),
                ("lu", Some(SolverKind::Lu)),
                ("bicgstab", Some(SolverKind::BiCgStab)),
            ],
        )?;
        o.model_preconditioner = choice(
            "preconditioner",
            self.preconditioner,
            &[
                ("auto", ModelPreconditioner::Auto),
                ("model", ModelPreconditioner::Model),
                ("cotangent", ModelPreconditioner::Cotangent),
            ],
        )?;
        o.model_refresh = usize::try_from(self.model_refresh)
            .ok()
            .filter(|&k| k >= 1)
            .ok_or_else(|| {
                PyValueError::new_err(format!(
                    "model_refresh must be a positive integer; got {}",
                    self.model_refresh
                ))
            })?;
        Ok(o)
    }
}

/// How to read one observer, by its type.
#[derive(Clone, Copy)]
enum Column {
    /// A float; `None` where the value does not exist (the volume of an open mesh): the key
    /// is then left out.
    Float(fn(&Observation) -> Option<f64>),
    /// A count.
    Int(fn(&Observation) -> i64),
    /// A flag.
    Bool(fn(&Observation) -> bool),
}

/// The observers by their log names (`quadfit_flows::observe::CSV_HEADER`).
const FIELDS: [(&str, Column); 12] = [
    ("step", Column::Int(|o| o.step as i64)),
    ("time", Column::Float(|o| Some(o.time))),
    ("area", Column::Float(|o| Some(o.area))),
    ("volume", Column::Float(|o| o.volume)),
    (
        "willmore_energy",
        Column::Float(|o| Some(o.willmore_energy)),
    ),
    ("max_abs_h", Column::Float(|o| Some(o.max_abs_h))),
    (
        "solver_iterations",
        Column::Int(|o| o.solver_iterations as i64),
    ),
    ("residual", Column::Float(|o| Some(o.residual))),
    ("energy", Column::Float(|o| Some(o.energy))),
    ("min_angle", Column::Float(|o| Some(o.min_angle))),
    ("step_length", Column::Float(|o| Some(o.step_length))),
    ("redistributed", Column::Bool(|o| o.redistributed)),
];

/// One observation as a dict of Python scalars.
fn observation_dict<'py>(py: Python<'py>, o: &Observation) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, column) in FIELDS {
        match column {
            Column::Float(get) => {
                if let Some(x) = get(o) {
                    d.set_item(name, x)?;
                }
            }
            Column::Int(get) => d.set_item(name, get(o))?,
            Column::Bool(get) => d.set_item(name, get(o))?,
        }
    }
    Ok(d)
}

/// The log as a dict of 1-d arrays (float64, int64 or bool), one entry per observation.
fn log_dict<'py>(py: Python<'py>, log: &[Observation]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, column) in FIELDS {
        match column {
            Column::Float(get) => {
                if let Some(xs) = log.iter().map(get).collect::<Option<Vec<f64>>>() {
                    d.set_item(name, PyArray1::from_vec(py, xs))?;
                }
            }
            Column::Int(get) => d.set_item(name, PyArray1::from_iter(py, log.iter().map(get)))?,
            Column::Bool(get) => d.set_item(name, PyArray1::from_iter(py, log.iter().map(get)))?,
        }
    }
    Ok(d)
}

/// What a run of [`fair`] ends with: the positions, the log, and why it stopped early.
type FairResult<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyDict>,
    Option<String>,
);

/// Runs `steps` steps of the flow on the mesh `V`, `F`: `(V, log, failure)`, `V` the last
/// good positions, `failure` the message of the step that failed (`None` when every step, or
/// every step until the callback returned `False`, succeeded).
#[pyfunction]
#[pyo3(signature = (v, f, steps, args_callback, flow, dt, relative_dt, spontaneous_curvature,
    stepping, redistribution, fix_boundary, preserve, adaptive, energy_tolerance, scheme, roughness_penalty, solver,
    preconditioner, model_refresh))]
#[allow(clippy::too_many_arguments)]
pub fn fair<'py>(
    py: Python<'py>,
    v: &Bound<'py, PyAny>,
    f: &Bound<'py, PyAny>,
    steps: i64,
    args_callback: Option<Bound<'py, PyAny>>,
    flow: &str,
    dt: f64,
    relative_dt: bool,
    spontaneous_curvature: Option<f64>,
    stepping: &str,
    redistribution: bool,
    fix_boundary: &str,
    preserve: Option<&str>,
    adaptive: bool,
    energy_tolerance: f64,
    scheme: Option<&str>,
    roughness_penalty: Option<f64>,
    solver: &str,
    preconditioner: &str,
    model_refresh: i64,
) -> PyResult<FairResult<'py>> {
    let steps = usize::try_from(steps).map_err(|_| {
        PyValueError::new_err(format!("steps must be a non-negative integer; got {steps}"))
    })?;
    let args = FairArgs {
        flow,
        dt,
        relative_dt,
        spontaneous_curvature,
        stepping,
        redistribution,
        fix_boundary,
        preserve,
        adaptive,
        energy_tolerance,
        scheme,
        roughness_penalty,
        solver,
        preconditioner,
        model_refresh,
    };
    let mesh = input::mesh(v, f)?;
    let options = args.options(mesh.area())?;
    let mut flow = detached(py, move || {
        Flow::new(mesh, options).map_err(|e| PyValueError::new_err(format!("V, F: {e}")))
    })?;
    let mut log = vec![flow.observe()];
    let mut failure = None;
    for _ in 0..steps {
        py.check_signals()?;
        let stepped = detached(py, || Ok(flow.step().map(|_| flow.observe())))?;
        match stepped {
            Ok(o) => {
                log.push(o);
                if let Some(callback) = &args_callback {
                    let positions = rows3(py, flow.mesh().positions().to_vec());
                    let go_on = callback.call1((o.step, positions, observation_dict(py, &o)?))?;
                    if go_on.is(PyBool::new(py, false)) {
                        break;
                    }
                }
            }
            Err(e) => {
                failure = Some(e.to_string());
                break;
            }
        }
    }
    let positions = rows3(py, flow.mesh().positions().to_vec());
    Ok((positions, log_dict(py, &log)?, failure))
}
