//! The HiGHS backend (cargo feature `highs`): solves a linear [`Model`] (a MILP) with HiGHS.
//!
//! Consumes: a linear [`Model`] (no cones, no quadratic objective terms), or an LP/MPS file
//! such as those written by [`crate::milp::lp`] and [`crate::milp::mps`]. Produces: a
//! [`HighsOutcome`] with the status, the solution, the objective, the dual bound and the gap.
//!
//! HiGHS is built from source by the `highs-sys` crate, which needs cmake, a C++ compiler and
//! libclang (for bindgen) at build time; the default build of mtlc does not use it.
//!
//! Every HiGHS model status is mapped explicitly to a [`HighsStatus`]; HiGHS errors become
//! diagnostics (`E0460`–`E0462`), never panics.
//!
//! HiGHS runs with its presolve on. When it reports the model infeasible (or infeasible or
//! unbounded), the same model is solved once more, by a fresh HiGHS instance with presolve off
//! and the same options, within what remains of the time limit; the outcome is the second run's
//! and says so ([`HighsOutcome::presolve_retried`]). A model that is feasible only within
//! tolerances can be declared infeasible by HiGHS with presolve and still be solved without it
//! (`docs/milp.md`, HiGHS backend).

use std::ffi::CString;
use std::path::Path;
use std::time::{Duration, Instant};

use ::highs as hs;

use crate::diag::{Diagnostic, codes};
use crate::milp::{Model, Sense, VarKind};

/// Settings of a HiGHS run.
#[derive(Clone, Debug, PartialEq)]
pub struct HighsOptions {
    /// Wall-clock limit in seconds (default: none).
    pub time_limit: Option<f64>,
    /// Branch-and-bound node limit, HiGHS's `mip_max_nodes` (default: none; above
    /// `i32::MAX` it is none).
    pub node_limit: Option<u64>,
    /// Relative MIP gap at which to stop (default: none, HiGHS's own 1e-4).
    pub mip_rel_gap: Option<f64>,
    /// Number of threads (default: 1, for reproducible runs).
    pub threads: u32,
    /// Random seed of HiGHS's heuristics (default: 0).
    pub seed: u32,
    /// Primal feasibility tolerance (default: none, HiGHS's own 1e-7). HiGHS's QP solver can
    /// stop a few 1e-6 short of feasible on a well-posed QP and then reports a solve error.
    pub primal_feasibility_tolerance: Option<f64>,
}

impl Default for HighsOptions {
    fn default() -> Self {
        Self {
            time_limit: None,
            node_limit: None,
            mip_rel_gap: None,
            threads: 1,
            seed: 0,
            primal_feasibility_tolerance: None,
        }
    }
}

/// How a HiGHS run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HighsStatus {
    /// Solved to optimality (within the MIP gap).
    Optimal,
    /// Proven infeasible.
    Infeasible,
    /// Proven unbounded.
    Unbounded,
    /// Infeasible or unbounded; HiGHS did not tell which (presolve).
    InfeasibleOrUnbounded,
    /// The time limit was reached.
    TimeLimit {
        /// Whether a feasible solution was found before the limit.
        has_solution: bool,
    },
    /// The node limit was reached (HiGHS reports its solution limit, which `mip_max_nodes`
    /// sets; this crate sets no other solution limit).
    NodeLimit {
        /// Whether a feasible solution was found before the limit.
        has_solution: bool,
    },
    /// Any other end (iteration or memory limit, interrupt, solver error); the text
    /// names the HiGHS status.
    Other(&'static str),
}

/// The result of a HiGHS run.
#[derive(Clone, Debug, PartialEq)]
pub struct HighsOutcome {
    /// How the run ended.
    pub status: HighsStatus,
    /// Values of the variables, in [`Model::vars`] order (in column order for a file), when
    /// HiGHS has a feasible solution.
    pub x: Option<Vec<f64>>,
    /// Objective value of `x` (including the objective's constant), when there is an `x`.
    pub objective: Option<f64>,
    /// Best proven lower bound on the objective: the MIP dual bound for a model with integer
    /// variables, the objective for a solved LP.
    pub bound: Option<f64>,
    /// Relative MIP gap reported by HiGHS, for a model with integer variables and a solution.
    pub gap: Option<f64>,
    /// Wall-clock time of the run (of both runs, when [`Self::presolve_retried`]).
    pub time: Duration,
    /// Whether the first run, with presolve, ended `Infeasible` or `InfeasibleOrUnbounded`, so
    /// that every other field is that of a second run with presolve off.
    pub presolve_retried: bool,
}

/// Solves a linear `model` with HiGHS. Fails (`E0460`) on a model with cones or quadratic
/// terms, on an invalid model ([`Model::validate`]), and (`E0461`) when HiGHS rejects the
/// model or an option.
pub fn solve(model: &Model, opts: &HighsOptions) -> Result<HighsOutcome, Diagnostic> {
    if !model.is_linear() {
        return Err(Diagnostic::error(
            codes::E0460_HIGHS_NOT_LINEAR,
            format!(
                "the HiGHS backend takes linear models only, this one has {} cones and {} \
                 quadratic objective terms",
                model.cones.len(),
                model.objective.quadratic.len()
            ),
        )
        .with_help(
            "use the polyhedral distance encoding (`--distance polyhedral`) and a linear \
             objective, or the built-in solver",
        ));
    }
    model.validate()?;
    let load = || {
        let mut pb = hs::RowProblem::default();
        let mut cost = vec![0.0; model.vars.len()];
        for &(v, c) in model.objective.linear.terms() {
            cost[v.index()] = c;
        }
        let cols: Vec<hs::Col> = model
            .vars
            .iter()
            .zip(&cost)
            .map(|(var, &c)| {
                pb.add_column_with_integrality(c, var.lo..=var.hi, var.kind == VarKind::Binary)
            })
            .collect();
        for row in &model.rows {
            let rhs = row.rhs - row.expr.constant_part();
            let factors: Vec<(hs::Col, f64)> = row
                .expr
                .terms()
                .iter()
                .map(|&(v, c)| (cols[v.index()], c))
                .collect();
            match row.sense {
                Sense::Le => pb.add_row(f64::NEG_INFINITY..=rhs, factors),
                Sense::Eq => pb.add_row(rhs..=rhs, factors),
            }
        }
        pb.try_optimise(hs::Sense::Minimise)
            .map_err(|e| highs_failed("HiGHS rejected the model", e))
    };
    let offset = model.objective.linear.constant_part();
    run(load, opts, offset)
}

/// Reads an LP or MPS file (chosen by its extension) with HiGHS's own reader and solves it.
/// The values in [`HighsOutcome::x`] are in the file's column order; the objective includes
/// the file's objective constant. Fails (`E0462`) when HiGHS cannot read the file.
pub fn solve_file(path: &Path, opts: &HighsOptions) -> Result<HighsOutcome, Diagnostic> {
    let shown = path.display().to_string();
    let cpath = CString::new(shown.clone()).map_err(|_| read_failed(&shown))?;
    let load = || {
        let mut highs = hs::Model::try_new(hs::ColProblem::default())
            .map_err(|e| highs_failed("HiGHS could not be started", e))?;
        if read_model(&mut highs, &cpath) == highs_sys::STATUS_ERROR {
            return Err(read_failed(&shown));
        }
        Ok(highs)
    };
    run(load, opts, 0.0)
}

/// Reads the file `path` into `highs` with `Highs_readModel` (the safe `highs` API has no file
/// reader) and returns the HiGHS status code. This is the only `unsafe` code in mtlc.
#[allow(unsafe_code, reason = "the safe highs API has no file reader")]
fn read_model(highs: &mut hs::Model, path: &std::ffi::CStr) -> highs_sys::HighsInt {
    // SAFETY: `highs.as_mut_ptr()` is the live HiGHS instance owned by `highs`, borrowed
    // mutably for the whole call; `path` is a NUL-terminated string that outlives the call.
    // `Highs_readModel` keeps neither pointer after it returns.
    unsafe { highs_sys::Highs_readModel(highs.as_mut_ptr(), path.as_ptr()) }
}

/// Runs HiGHS with presolve on the model `load` gives and, when that run ends `Infeasible` or
/// `InfeasibleOrUnbounded`, once more with presolve off on a fresh model from `load`, with the
/// time limit's remainder (a fresh instance: HiGHS's own run clock would count the first run
/// again); `offset` is added to the objective.
fn run(
    load: impl Fn() -> Result<hs::Model, Diagnostic>,
    opts: &HighsOptions,
    offset: f64,
) -> Result<HighsOutcome, Diagnostic> {
    let start = Instant::now();
    let first = run_once(load()?, opts, true, offset)?;
    if !matches!(
        first.status,
        HighsStatus::Infeasible | HighsStatus::InfeasibleOrUnbounded
    ) {
        return Ok(first);
    }
    let remaining = HighsOptions {
        time_limit: opts
            .time_limit
            .map(|t| (t - start.elapsed().as_secs_f64()).max(0.0)),
        ..opts.clone()
    };
    let retry = run_once(load()?, &remaining, false, offset)?;
    Ok(HighsOutcome {
        time: start.elapsed(),
        presolve_retried: true,
        ..retry
    })
}

/// Sets the options (`presolve`: HiGHS's default presolve, else `presolve = "off"`), runs
/// HiGHS once and maps the outcome; `offset` is added to the objective. HiGHS reports a finite
/// MIP dual bound only for models with integer columns.
fn run_once(
    mut highs: hs::Model,
    opts: &HighsOptions,
    presolve: bool,
    offset: f64,
) -> Result<HighsOutcome, Diagnostic> {
    set(
        &mut highs,
        "threads",
        i32::try_from(opts.threads).unwrap_or(i32::MAX),
    )?;
    set(
        &mut highs,
        "random_seed",
        i32::try_from(opts.seed).unwrap_or(i32::MAX),
    )?;
    if !presolve {
        set(&mut highs, "presolve", "off")?;
    }
    if let Some(t) = opts.time_limit {
        set(&mut highs, "time_limit", t)?;
    }
    if let Some(n) = opts.node_limit.and_then(|n| i32::try_from(n).ok()) {
        set(&mut highs, "mip_max_nodes", n)?;
    }
    if let Some(g) = opts.mip_rel_gap {
        set(&mut highs, "mip_rel_gap", g)?;
    }
    if let Some(t) = opts.primal_feasibility_tolerance {
        set(&mut highs, "primal_feasibility_tolerance", t)?;
    }
    let start = Instant::now();
    let solved = highs
        .try_solve()
        .map_err(|e| highs_failed("HiGHS failed while solving", e))?;
    let time = start.elapsed();
    let has_solution = solved
        .int_info_value(c"primal_solution_status")
        .is_ok_and(|s| s == i64::from(highs_sys::SOLUTION_STATUS_FEASIBLE));
    let status = map_status(solved.status(), has_solution);
    let x = has_solution.then(|| solved.get_solution().columns().to_vec());
    let objective = has_solution.then(|| solved.objective_value() + offset);
    let dual_bound = solved
        .double_info_value(c"mip_dual_bound")
        .ok()
        .filter(|b| b.is_finite());
    let is_mip = dual_bound.is_some();
    let bound = if is_mip {
        dual_bound.map(|b| b + offset)
    } else if status == HighsStatus::Optimal {
        objective
    } else {
        None
    };
    let gap = if is_mip && has_solution {
        solved
            .double_info_value(c"mip_gap")
            .ok()
            .filter(|g| g.is_finite())
    } else {
        None
    };
    Ok(HighsOutcome {
        status,
        x,
        objective,
        bound,
        gap,
        time,
        presolve_retried: false,
    })
}

fn set<V: hs::HighsOptionValue>(
    highs: &mut hs::Model,
    name: &str,
    value: V,
) -> Result<(), Diagnostic> {
    highs.try_set_option(name, value).map_err(|_| {
        Diagnostic::error(
            codes::E0461_HIGHS_FAILED,
            format!("HiGHS rejected the value of option `{name}`"),
        )
        .with_help("check the HiGHS options: time limit and gap must be non-negative")
    })
}

/// Maps every HiGHS model status to a [`HighsStatus`].
fn map_status(status: hs::HighsModelStatus, has_solution: bool) -> HighsStatus {
    use hs::HighsModelStatus as M;
    match status {
        M::Optimal => HighsStatus::Optimal,
        M::Infeasible => HighsStatus::Infeasible,
        M::Unbounded => HighsStatus::Unbounded,
        M::UnboundedOrInfeasible => HighsStatus::InfeasibleOrUnbounded,
        M::ReachedTimeLimit => HighsStatus::TimeLimit { has_solution },
        M::NotSet => HighsStatus::Other("not set"),
        M::LoadError => HighsStatus::Other("load error"),
        M::ModelError => HighsStatus::Other("model error"),
        M::PresolveError => HighsStatus::Other("presolve error"),
        M::SolveError => HighsStatus::Other("solve error"),
        M::PostsolveError => HighsStatus::Other("postsolve error"),
        M::ModelEmpty => HighsStatus::Other("model empty"),
        M::ObjectiveBound => HighsStatus::Other("objective bound reached"),
        M::ObjectiveTarget => HighsStatus::Other("objective target reached"),
        M::ReachedIterationLimit => HighsStatus::Other("iteration limit reached"),
        M::Unknown => HighsStatus::Other("unknown"),
        M::ReachedSolutionLimit => HighsStatus::NodeLimit { has_solution },
        M::ReachedInterrupt => HighsStatus::Other("interrupted"),
        M::ReachedMemoryLimit => HighsStatus::Other("memory limit reached"),
        _ => HighsStatus::Other("unrecognised status"),
    }
}

fn highs_failed(what: &str, status: hs::HighsStatus) -> Diagnostic {
    Diagnostic::error(
        codes::E0461_HIGHS_FAILED,
        format!("{what} (status {status:?})"),
    )
    .with_help("run `mtlc emit --format lp` and inspect the model, or try the built-in solver")
}

fn read_failed(path: &str) -> Diagnostic {
    Diagnostic::error(
        codes::E0462_HIGHS_READ,
        format!("HiGHS could not read the model file `{path}`"),
    )
    .with_help("the file must exist and be in CPLEX LP (`.lp`) or MPS (`.mps`) format")
}
