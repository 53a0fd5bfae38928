//! The native module `mtlc._mtlc` of the Python package `mtlc` (PyO3).
//!
//! Consumes: mission text (or a path), signals as Python mappings of 1-D float arrays (a dict of
//! numpy arrays, a pandas DataFrame: anything whose `m[name]` numpy can read as float64), rows
//! of floats for the monitor. Produces: Python data (dicts, lists, numpy arrays) built from the
//! main crate's results; every diagnostic becomes an `mtlc.MtlcError` carrying the rendered
//! message, the code and the labelled spans. Nothing here re-implements a stage: each method is
//! a call into the `mtlc` crate (`compile`, `semantics`, `synth`, `sim`, `milp`).

use std::path::PathBuf;

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple};

use mtlc::analysis::Analysed;
use mtlc::cli::{Color, ErrorFormat, Renderer};
use mtlc::diag::{Diagnostic, Diagnostics};
use mtlc::ir::{Spec, SpecId};
use mtlc::semantics::{self, Samples, Verdict};

create_exception!(
    mtlc,
    MtlcError,
    PyException,
    "A diagnostic of mtlc: `code` (e.g. 'E0201'), `message`, `labels` (list of (start, end, text) byte spans into `source`), `help`, and the rendered text as str(error)."
);

/// `diags` as an `MtlcError` (the first error's code and message; every diagnostic rendered).
fn error(py: Python<'_>, diags: &Diagnostics, name: &str, text: &str) -> PyErr {
    let rendered = Renderer::new(ErrorFormat::Plain, Color::Never).render(diags, name, text);
    let first: Option<&Diagnostic> = diags.iter().next();
    let err = MtlcError::new_err(rendered.trim_end().to_string());
    let value = err.value(py);
    let code = first.map_or("E0000", |d| d.code.as_str());
    let message = first.map_or_else(String::new, |d| d.message.clone());
    let help = first.and_then(|d| d.help.clone());
    let labels: Vec<(usize, usize, String)> = first.map_or_else(Vec::new, |d| {
        d.labels
            .iter()
            .map(|l| (l.span.start, l.span.end, l.text.clone()))
            .collect()
    });
    let set = || -> PyResult<()> {
        value.setattr("code", code)?;
        value.setattr("message", message)?;
        value.setattr("help", help)?;
        value.setattr("labels", labels)?;
        value.setattr("source", name)?;
        Ok(())
    };
    match set() {
        Ok(()) => err,
        Err(e) => e,
    }
}

fn one(py: Python<'_>, d: Diagnostic, name: &str, text: &str) -> PyErr {
    error(py, &Diagnostics::from(d), name, text)
}

/// A compiled mission: parsed, lowered and analysed.
#[pyclass(module = "mtlc._mtlc", frozen)]
struct Mission {
    analysed: Analysed,
    name: String,
    text: String,
}

/// The mission text and the name diagnostics show: a path (str or os.PathLike) to an existing
/// file is read, any other str is the text itself.
fn source_of(src: &Bound<'_, PyAny>) -> PyResult<(String, String)> {
    let path: Option<PathBuf> = if let Ok(s) = src.cast::<PyString>() {
        let s = s.to_str()?;
        let p = PathBuf::from(s);
        (!s.contains('\n') && p.is_file()).then_some(p)
    } else {
        match src.extract::<PathBuf>() {
            Ok(p) => Some(p),
            Err(_) => {
                return Err(PyTypeError::new_err(
                    "compile() takes the mission text or a path (str or os.PathLike)",
                ));
            }
        }
    };
    match path {
        Some(p) => {
            let name = p.display().to_string();
            let text = std::fs::read_to_string(&p).map_err(|e| {
                pyo3::exceptions::PyOSError::new_err(format!("cannot read `{name}`: {e}"))
            })?;
            Ok((name, text))
        }
        None => Ok(("<string>".to_string(), src.extract::<String>()?)),
    }
}

/// Compiles a mission (text, or a path to a `.mtl` file); raises `MtlcError` on bad input.
#[pyfunction]
fn compile(py: Python<'_>, source: &Bound<'_, PyAny>) -> PyResult<Mission> {
    let (name, text) = source_of(source)?;
    let analysed = py
        .detach(|| mtlc::compile(&text))
        .map_err(|d| error(py, &d, &name, &text))?;
    Ok(Mission {
        analysed,
        name,
        text,
    })
}

/// The verdict as an int8: 1 satisfied, 0 undetermined, -1 violated.
fn code_of(v: Verdict) -> i8 {
    match v {
        Verdict::Satisfied => 1,
        Verdict::Undetermined => 0,
        Verdict::Violated => -1,
    }
}

/// A Python object built from a JSON value (via `json.loads`).
fn json_to_py<'py>(py: Python<'py>, v: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v).map_err(|e| PyValueError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// A TypeError unless `signals` can be indexed by column name.
fn mapping(signals: &Bound<'_, PyAny>) -> PyResult<()> {
    if signals.hasattr("__getitem__")? && !signals.is_instance_of::<PyString>() {
        Ok(())
    } else {
        Err(PyTypeError::new_err(
            "signals must map column names to arrays (a dict of numpy arrays or a pandas DataFrame)",
        ))
    }
}

/// `values` read as a contiguous float64 array (numpy converts lists, Series, other dtypes).
fn column(py: Python<'_>, values: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    let np = py.import("numpy")?;
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", np.getattr("float64")?)?;
    let arr = np
        .call_method("ascontiguousarray", (values,), Some(&kwargs))
        .map_err(|e| PyValueError::new_err(format!("column `{name}`: {e}")))?;
    let arr: PyReadonlyArray1<'_, f64> = arr
        .extract()
        .map_err(|_| PyValueError::new_err(format!("column `{name}` must be one-dimensional")))?;
    let slice = arr
        .as_slice()
        .map_err(|e| PyValueError::new_err(format!("column `{name}`: {e}")))?;
    Ok(slice.to_vec())
}

impl Mission {
    fn mission(&self) -> &mtlc::ir::Mission {
        &self.analysed.mission
    }

    /// The specs named (`None`: every spec); E0508 for an unknown name.
    fn specs_of(&self, py: Python<'_>, spec: Option<&str>) -> PyResult<Vec<&Spec>> {
        semantics::check::select(self.mission(), spec)
            .map_err(|d| error(py, &d, &self.name, &self.text))
    }

    fn spec_id(&self, py: Python<'_>, spec: Option<&str>) -> PyResult<SpecId> {
        let m = self.mission();
        let index = match spec {
            Some(name) => {
                let specs = self.specs_of(py, Some(name))?;
                m.specs
                    .iter()
                    .position(|s| specs.first().is_some_and(|x| x.name.value == s.name.value))
            }
            None if m.specs.len() == 1 => Some(0),
            None => {
                return Err(PyValueError::new_err(format!(
                    "the mission has {} specs: name one with spec=",
                    m.specs.len()
                )));
            }
        };
        index
            .map(|i| SpecId(i as u32))
            .ok_or_else(|| PyValueError::new_err("no such spec"))
    }

    /// The samples of every signal the mission reads, from `signals[column]`.
    fn samples(&self, py: Python<'_>, signals: &Bound<'_, PyAny>) -> PyResult<Samples> {
        mapping(signals)?;
        let m = self.mission();
        let mut wanted = std::collections::BTreeSet::new();
        for atom in m.formulas.atoms() {
            wanted.extend(semantics::atoms::signals_of(&atom.kind, &m.regions));
        }
        let mut cols = Vec::new();
        for sig in wanted {
            let name = semantics::trace::column_name(m, sig)
                .map_err(|d| one(py, d, &self.name, &self.text))?;
            let values = signals.get_item(&name).map_err(|_| {
                one(
                    py,
                    Diagnostic::error(
                        mtlc::diag::codes::E0502_MISSING_COLUMN,
                        format!("the signals have no column `{name}`"),
                    )
                    .with_help(format!("add a `{name}` array (see docs/trace-format.md)")),
                    "<signals>",
                    "",
                )
            })?;
            let v = column(py, &values, &name)?;
            if let Some(k) = v.iter().position(|x| !x.is_finite()) {
                return Err(one(
                    py,
                    Diagnostic::error(
                        mtlc::diag::codes::E0505_NON_FINITE,
                        format!(
                            "value {} of column `{name}` at index {k} is not finite",
                            v[k]
                        ),
                    )
                    .with_help("NaN and infinities are not allowed"),
                    "<signals>",
                    "",
                ));
            }
            cols.push((sig, name, v));
        }
        let len = cols.first().map_or(0, |c| c.2.len());
        let mut samples = Samples::new(len);
        for (sig, name, v) in cols {
            if v.len() != len {
                return Err(one(
                    py,
                    Diagnostic::error(
                        mtlc::diag::codes::E0503_RAGGED_ROW,
                        format!(
                            "column `{name}` has {} samples but the first column has {len}",
                            v.len()
                        ),
                    )
                    .with_help("every column needs one value per sample"),
                    "<signals>",
                    "",
                ));
            }
            samples
                .insert(sig, v)
                .map_err(|d| one(py, d, "<signals>", ""))?;
        }
        Ok(samples)
    }
}

#[pymethods]
impl Mission {
    /// The spec names, in source order.
    #[getter]
    fn specs(&self) -> Vec<String> {
        self.mission()
            .specs
            .iter()
            .map(|s| s.name.value.clone())
            .collect()
    }

    /// The theory report as Python data: necessary lengths L(φ), discretisation, Riccati P,
    /// dwell times and nᵢ, Theorem 4's conditions (the JSON of `mtlc check --format json`).
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.analysed.report)
    }

    /// The trace columns the spec (or every spec) reads, sorted.
    #[pyo3(signature = (spec=None))]
    fn columns(&self, py: Python<'_>, spec: Option<&str>) -> PyResult<Vec<String>> {
        let specs = self.specs_of(py, spec)?;
        let m = self.mission();
        let mon =
            semantics::Monitor::new(m, &specs).map_err(|d| one(py, d, &self.name, &self.text))?;
        Ok(mon.columns().to_vec())
    }

    /// Checks a trace: `signals[column]` for every column the mission reads. Returns, per spec
    /// (a dict by name when `spec` is None), a dict with the verdict at index 0, the robustness
    /// pair, the fixing index, the witness, and per index the verdicts (int8: 1 satisfied,
    /// 0 undetermined, -1 violated) and the robustness pair (two float64 arrays).
    #[pyo3(signature = (spec, signals))]
    fn check<'py>(
        &self,
        py: Python<'py>,
        spec: Option<&str>,
        signals: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let specs = self.specs_of(py, spec)?;
        let samples = self.samples(py, signals)?;
        let m = self.mission();
        let computed = py.detach(|| -> Result<_, Diagnostic> {
            let report = semantics::check::check_samples(m, &samples, None, &specs)?;
            let ev = semantics::Evaluator::new(&m.formulas, &m.regions, &samples);
            let mut per = Vec::new();
            for s in &specs {
                let v: Vec<i8> = ev
                    .verdicts(s.root)?
                    .values()
                    .iter()
                    .map(|v| code_of(*v))
                    .collect();
                let r = ev.robustness_signal(s.root)?;
                let strong: Vec<f64> = r.values().iter().map(|x| x.strong).collect();
                let weak: Vec<f64> = r.values().iter().map(|x| x.weak).collect();
                per.push((v, strong, weak));
            }
            Ok((report, per))
        });
        let (report, per) = computed.map_err(|d| one(py, d, "<signals>", ""))?;
        let out = PyDict::new(py);
        for (rep, (v, strong, weak)) in report.specs.iter().zip(per) {
            let d = PyDict::new(py);
            d.set_item("verdict", rep.verdict.as_str())?;
            d.set_item("robustness", (rep.robustness.strong, rep.robustness.weak))?;
            d.set_item("fixed_at", rep.fixed_at)?;
            d.set_item("witness", json_to_py(py, &rep.witness)?)?;
            d.set_item("verdicts", PyArray1::from_vec(py, v))?;
            d.set_item("robustness_strong", PyArray1::from_vec(py, strong))?;
            d.set_item("robustness_weak", PyArray1::from_vec(py, weak))?;
            if spec.is_some() {
                return Ok(d.into_any());
            }
            out.set_item(&rep.name, d)?;
        }
        Ok(out.into_any())
    }

    /// The mixed-integer model of the spec at ℓ = 0 as text: `format` is "lp", "mps", "json" or
    /// "text"; `horizon` overrides the mission's N.
    #[pyo3(signature = (spec=None, format="lp", horizon=None))]
    fn emit(
        &self,
        py: Python<'_>,
        spec: Option<&str>,
        format: &str,
        horizon: Option<u32>,
    ) -> PyResult<String> {
        let id = self.spec_id(py, spec)?;
        let opts = mtlc::synth::SynthOptions {
            horizon,
            ..mtlc::synth::SynthOptions::default()
        };
        let enc = mtlc::synth::encode_initial(&self.analysed, id, &opts)
            .map_err(|d| error(py, &d, &self.name, &self.text))?;
        let text = match format {
            "lp" => mtlc::milp::lp::to_lp(&enc.model),
            "mps" => mtlc::milp::mps::to_mps(&enc.model, "mtlc"),
            "json" => mtlc::milp::json::to_json(&enc.model),
            "text" => Ok(mtlc::milp::print::to_text(&enc.model)),
            other => {
                return Err(PyValueError::new_err(format!(
                    "format must be 'lp', 'mps', 'json' or 'text', not {other:?}"
                )));
            }
        };
        text.map_err(|d| one(py, d, &self.name, &self.text))
    }

    /// One open-loop plan at ℓ = 0 with the built-in solver (at most `node_limit` nodes, and
    /// `time_limit` seconds when given): a dict with the status, what stopped the solve
    /// (`stopped_by`: `proven`, `node_limit`, `time_limit` or `other`), objective, bound, gap,
    /// nodes, whether the plan weakly satisfies
    /// the spec, and the plan's inputs (N × m) and outputs ((N + 1) × p) as numpy arrays
    /// (None without a plan), plus the diagnostics explaining a missing plan.
    #[pyo3(signature = (spec=None, horizon=None, node_limit=mtlc::synth::DEFAULT_NODE_LIMIT, time_limit=None))]
    fn synth<'py>(
        &self,
        py: Python<'py>,
        spec: Option<&str>,
        horizon: Option<u32>,
        node_limit: u64,
        time_limit: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (node_limit, time_limit) = limits(node_limit, time_limit)?;
        let id = self.spec_id(py, spec)?;
        let opts = mtlc::synth::SynthOptions {
            horizon,
            node_limit,
            time_limit,
            ..mtlc::synth::SynthOptions::default()
        };
        let analysed = &self.analysed;
        let rep = py
            .detach(|| mtlc::synth::plan_once(analysed, id, &opts))
            .map_err(|d| error(py, &d, &self.name, &self.text))?;
        let d = PyDict::new(py);
        d.set_item("spec", &rep.spec)?;
        d.set_item("horizon", rep.horizon)?;
        d.set_item("status", rep.solve.status.as_str())?;
        d.set_item("stopped_by", rep.solve.stopped_by.as_str())?;
        d.set_item("objective", rep.solve.objective)?;
        d.set_item("bound", rep.solve.bound)?;
        d.set_item("gap", rep.solve.gap)?;
        d.set_item("nodes", rep.solve.nodes)?;
        let rows = |v: &[nalgebra::DVector<f64>]| -> Vec<Vec<f64>> {
            v.iter().map(|x| x.iter().copied().collect()).collect()
        };
        match &rep.plan {
            Some(p) => {
                d.set_item("satisfied", p.satisfied)?;
                d.set_item("inputs", matrix(py, &rows(&p.inputs))?)?;
                d.set_item("outputs", matrix(py, &rows(&p.outputs))?)?;
            }
            None => {
                d.set_item("satisfied", false)?;
                d.set_item("inputs", py.None())?;
                d.set_item("outputs", py.None())?;
            }
        }
        let messages: Vec<String> = rep.diagnostics.iter().map(|x| x.message.clone()).collect();
        d.set_item("diagnostics", messages)?;
        Ok(d)
    }

    /// The closed loop of `mtlc synth --simulate` (Algorithm 1, the built-in solver; the
    /// mission's termination and failure policies): `horizon` overrides N, `steps` the step
    /// limit, `seed` the disturbance seed, `node_limit`, `time_limit` (none by default) and
    /// `gap` bound each solve. Returns a
    /// dict: `trace` (column name → float64 array, the columns of `trace.csv`), `solves` (one
    /// dict per solve: step, reason, status, stopped_by, objective, nodes, seconds, clamped,
    /// failure),
    /// `verdict` (the data of `verdicts.json`: the spec on the realised trace with its
    /// robustness pair as two floats, per explorer),
    /// `summary` (the data of `summary.json`) and `diagnostics` (the run's messages). Ctrl-C
    /// stops the run at the start of a step and raises KeyboardInterrupt.
    #[pyo3(signature = (spec=None, horizon=None, steps=None, seed=None, node_limit=mtlc::synth::DEFAULT_NODE_LIMIT, time_limit=None, gap=mtlc::synth::DEFAULT_REL_GAP))]
    #[allow(clippy::too_many_arguments)]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        spec: Option<&str>,
        horizon: Option<u32>,
        steps: Option<u32>,
        seed: Option<u64>,
        node_limit: u64,
        time_limit: Option<f64>,
        gap: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (node_limit, time_limit) = limits(node_limit, time_limit)?;
        if !(gap.is_finite() && gap >= 0.0) {
            return Err(PyValueError::new_err("gap must be a finite number >= 0"));
        }
        let max_steps = mtlc::limits::MAX_STEPS;
        if steps.is_some_and(|s| !(1..=max_steps).contains(&s)) {
            return Err(PyValueError::new_err(format!(
                "steps must be a whole number from 1 to {max_steps}"
            )));
        }
        let id = self.spec_id(py, spec)?;
        let opts = mtlc::synth::SynthOptions {
            horizon,
            node_limit,
            time_limit,
            rel_gap: gap,
            ..mtlc::synth::SynthOptions::default()
        };
        let analysed = &self.analysed;
        let mut setup = mtlc::synth::closed_loop_setup(analysed, &opts)
            .map_err(|d| error(py, &d, &self.name, &self.text))?;
        if let Some(s) = steps {
            setup.max_steps = s as usize;
        }
        if let Some(s) = seed {
            setup.seed = s;
        }
        let mut signals = Signals::default();
        let run = py.detach(|| {
            let mut planner = mtlc::synth::MissionPlanner::new(analysed, id, opts);
            mtlc::sim::run_observed(&setup, &mut planner, &mut signals)
        });
        if let Some(e) = signals.error.into_inner() {
            return Err(e);
        }
        let result =
            run.map_err(|d| error(py, &d.into_iter().collect(), &self.name, &self.text))?;
        let verdict = mtlc::synth::SimulationReport::new(analysed, id, &result)
            .map_err(|d| error(py, &d, &self.name, &self.text))?;
        let trace = PyDict::new(py);
        for (j, name) in result.trace.columns().iter().enumerate() {
            let col: Vec<f64> = result.trace.rows().iter().map(|r| r[j]).collect();
            trace.set_item(name, PyArray1::from_vec(py, col))?;
        }
        let solves = json_to_py(py, &result.solves)?;
        for (record, s) in solves.try_iter()?.zip(&result.solves) {
            record?.set_item("seconds", s.seconds)?;
        }
        let d = PyDict::new(py);
        d.set_item("trace", trace)?;
        d.set_item("solves", solves)?;
        let v = json_to_py(py, &verdict)?;
        v.set_item(
            "robustness",
            (verdict.robustness.strong, verdict.robustness.weak),
        )?;
        d.set_item("verdict", v)?;
        d.set_item(
            "summary",
            py.import("json")?
                .call_method1("loads", (result.summary_json(),))?,
        )?;
        let messages: Vec<String> = result
            .diagnostics()
            .iter()
            .map(|x| x.message.clone())
            .collect();
        d.set_item("diagnostics", messages)?;
        Ok(d)
    }

    /// An online monitor of the spec (or of every spec, one verdict each).
    #[pyo3(signature = (spec=None))]
    fn monitor(&self, py: Python<'_>, spec: Option<&str>) -> PyResult<Monitor> {
        let specs = self.specs_of(py, spec)?;
        let inner = semantics::Monitor::new(self.mission(), &specs)
            .map_err(|d| one(py, d, &self.name, &self.text))?;
        Ok(Monitor {
            inner: std::sync::Mutex::new(Some(inner)),
        })
    }

    fn __repr__(&self) -> String {
        format!("<mtlc.Mission {} specs={:?}>", self.name, self.specs())
    }
}

/// Watches for Ctrl-C during a closed loop: asks the run to stop at the start of the first
/// step after a pending Python signal handler raised, and keeps that exception.
#[derive(Default)]
struct Signals {
    error: std::cell::RefCell<Option<PyErr>>,
}

impl mtlc::sim::Observer for Signals {
    fn stop_requested(&self) -> bool {
        if self.error.borrow().is_some() {
            return true;
        }
        match Python::attach(|py| py.check_signals()) {
            Ok(()) => false,
            Err(e) => {
                *self.error.borrow_mut() = Some(e);
                true
            }
        }
    }
}

/// A rows × columns float64 array (0 × 0 when there is no row).
/// The solve limits of `synth` and `simulate`: a node limit of at least 1 and, when given, a
/// positive time limit of at most `MAX_TIME_LIMIT_SECS` seconds.
fn limits(node_limit: u64, time_limit: Option<f64>) -> PyResult<(u64, Option<std::time::Duration>)> {
    if node_limit == 0 {
        return Err(PyValueError::new_err("node_limit must be at least 1"));
    }
    let time_limit = time_limit
        .map(|t| {
            mtlc::limits::duration(t)
                .ok()
                .filter(|d| !d.is_zero())
                .ok_or_else(|| {
                    PyValueError::new_err(format!(
                        "time_limit must be a positive number of seconds, at most {:e}",
                        mtlc::limits::MAX_TIME_LIMIT_SECS
                    ))
                })
        })
        .transpose()?;
    Ok((node_limit, time_limit))
}

fn matrix<'py>(py: Python<'py>, rows: &[Vec<f64>]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    if rows.is_empty() {
        return Ok(PyArray2::zeros(py, [0, 0], false));
    }
    PyArray2::from_vec2(py, rows).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// An online monitor (see `mtlc.Mission.monitor`).
#[pyclass(module = "mtlc._mtlc", frozen)]
struct Monitor {
    /// `None` once finished.
    inner: std::sync::Mutex<Option<semantics::Monitor>>,
}

/// (indices, verdicts) of a decision: an int64 array and an int8 array of shape (n, specs).
fn decided<'py>(py: Python<'py>, d: &semantics::Decided) -> PyResult<Bound<'py, PyTuple>> {
    let n = d.len();
    let idx: Vec<i64> = (0..n).map(|i| (d.first + i) as i64).collect();
    let codes: Vec<i8> = d.verdicts.iter().map(|v| code_of(*v)).collect();
    let arr = PyArray1::from_vec(py, codes).reshape([n, d.specs])?;
    PyTuple::new(py, [PyArray1::from_vec(py, idx).into_any(), arr.into_any()])
}

impl Monitor {
    fn with<R>(&self, f: impl FnOnce(&mut semantics::Monitor) -> PyResult<R>) -> PyResult<R> {
        let mut guard = self
            .inner
            .lock()
            .map_err(|_| PyValueError::new_err("the monitor is in use"))?;
        match guard.as_mut() {
            Some(m) => f(m),
            None => Err(PyValueError::new_err("the monitor is finished")),
        }
    }

    /// One row in `columns` order from a sequence of floats or a mapping by column name.
    fn row(m: &semantics::Monitor, sample: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
        if sample.cast::<PyDict>().is_ok() || sample.hasattr("keys")? {
            m.columns()
                .iter()
                .map(|c| {
                    sample
                        .get_item(c)
                        .map_err(|_| PyValueError::new_err(format!("the sample has no `{c}`")))?
                        .extract::<f64>()
                })
                .collect()
        } else {
            sample.extract::<Vec<f64>>()
        }
    }
}

#[pymethods]
impl Monitor {
    /// The columns a sample holds, in order.
    #[getter]
    fn columns(&self) -> PyResult<Vec<String>> {
        self.with(|m| Ok(m.columns().to_vec()))
    }

    /// The monitored specs, in verdict order.
    #[getter]
    fn specs(&self) -> PyResult<Vec<String>> {
        self.with(|m| Ok(m.specs().to_vec()))
    }

    /// Samples held now (at most L(φ) after a push, for bounded specs).
    #[getter]
    fn retained(&self) -> PyResult<usize> {
        self.with(|m| Ok(m.retained()))
    }

    /// The necessary length L(φ) bounding the samples held, or None for unbounded specs.
    #[getter]
    fn bound(&self) -> PyResult<Option<u64>> {
        self.with(|m| Ok(m.bound()))
    }

    /// Adds one sample (a sequence in `columns` order, or a mapping by column name) and returns
    /// the indices it decided as (indices, verdicts) arrays.
    fn push<'py>(
        &self,
        py: Python<'py>,
        sample: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        self.with(|m| {
            let row = Self::row(m, sample)?;
            let d = m.push(&row).map_err(|d| one(py, d, "<sample>", ""))?;
            decided(py, &d)
        })
    }

    /// Adds many samples (`signals[column]` arrays of equal length, like `Mission.check`) and
    /// returns the indices decided, as (indices, verdicts) arrays.
    fn extend<'py>(
        &self,
        py: Python<'py>,
        signals: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        mapping(signals)?;
        self.with(|m| {
            let cols = m
                .columns()
                .iter()
                .map(|c| {
                    let v = signals.get_item(c).map_err(|_| {
                        PyValueError::new_err(format!("the signals have no column `{c}`"))
                    })?;
                    column(py, &v, c)
                })
                .collect::<PyResult<Vec<_>>>()?;
            let len = cols.first().map_or(0, Vec::len);
            if cols.iter().any(|c| c.len() != len) {
                return Err(PyValueError::new_err("the columns differ in length"));
            }
            let mut all = semantics::Decided {
                first: m.next_index(),
                specs: m.specs().len(),
                verdicts: Vec::new(),
            };
            let mut row = vec![0.0; cols.len()];
            for k in 0..len {
                for (r, c) in row.iter_mut().zip(&cols) {
                    *r = c[k];
                }
                m.append(&row).map_err(|d| one(py, d, "<signals>", ""))?;
                if m.due() || k + 1 == len {
                    let d = m.poll().map_err(|d| one(py, d, "<signals>", ""))?;
                    all.verdicts.extend(d.verdicts);
                }
            }
            decided(py, &all)
        })
    }

    /// Ends the stream: the indices not decided yet with their final verdicts (0 where the
    /// trace is too short to decide). The monitor cannot be used afterwards.
    fn finish<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let mut guard = self
            .inner
            .lock()
            .map_err(|_| PyValueError::new_err("the monitor is in use"))?;
        let m = guard
            .take()
            .ok_or_else(|| PyValueError::new_err("the monitor is finished"))?;
        let d = m.finish().map_err(|d| one(py, d, "<sample>", ""))?;
        decided(py, &d)
    }
}

/// The verdict names of the int8 codes, for display: {1: 'satisfied', 0: 'undetermined',
/// -1: 'violated'}.
#[pyfunction]
fn verdict_names(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    for v in [Verdict::Satisfied, Verdict::Undetermined, Verdict::Violated] {
        d.set_item(code_of(v), v.as_str())?;
    }
    Ok(d)
}

#[pymodule]
fn _mtlc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("MtlcError", m.py().get_type::<MtlcError>())?;
    m.add_function(wrap_pyfunction!(compile, m)?)?;
    m.add_function(wrap_pyfunction!(verdict_names, m)?)?;
    m.add_class::<Mission>()?;
    m.add_class::<Monitor>()?;
    Ok(())
}
