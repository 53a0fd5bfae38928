//! Branch-and-bound over dual simplex relaxations (Clarabel for models with cones).
//!
//! Consumes: a [`Model`] (linear rows, second-order cones, convex objective, binaries),
//! [`Settings`] and optionally a start point (e.g. the shifted previous plan of the closed
//! loop). Produces: an [`Outcome`] — status, point, objective, bound, gap, node count and
//! timings. Failing statuses become E06xx diagnostics through [`Outcome::diagnostic`].
//!
//! Stages: validation → [`presolve`] (propagation, fixing and substitution of binaries,
//! redundant rows, big-M tightening) → the node relaxation built once ([`lp::Simplex`] for
//! linear models, warm-started from each node's parent; [`clarabel::ClarabelRelaxation`] for
//! cones and quadratic objectives) → start check and polish ([`heuristics`]) →
//! [`bnb::search`] (root dive; relax-and-fix when the dive finds nothing and the neighbourhood
//! search once the tree stalls, both in [`lns`] and both re-entering [`solve`] on sub-models) →
//! a final polish solve at tight tolerance with the incumbent's binaries fixed. [`complete`]
//! turns a partial point into a start.

pub mod bnb;
pub mod clarabel;
pub mod conflict;
pub mod fixtures;
pub mod heuristics;
pub mod lns;
pub mod lp;
pub mod presolve;
pub mod relaxation;
pub mod settings;
pub mod status;

use std::fmt;
use std::time::{Duration, Instant};

pub use settings::{Branching, DEFAULT_REL_GAP, NodeSelection, Settings};
pub use status::Status;

use crate::diag::{Diagnostic, codes};
use crate::milp::{LinExpr, Model, VarId, VarKind};
use heuristics::{Incumbent, is_feasible, objective_value, polish};
use presolve::{PresolveStats, Presolved, Propagator};
use relaxation::{RelaxStatus, Relaxation};

/// Feasibility tolerance used to accept a caller-supplied start as it is.
const START_TOL: f64 = 1e-6;

/// The result of [`solve`].
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// Why the search stopped.
    pub status: Status,
    /// The best point found (indexed like the model's variables).
    pub x: Option<Vec<f64>>,
    /// Objective at `x` (+∞ without a point).
    pub objective: f64,
    /// Proven lower bound on the optimum.
    pub bound: f64,
    /// Relative gap (objective − bound) / max(|objective|, 1e-9); +∞ without a point.
    pub gap: f64,
    /// Relaxations solved in the tree.
    pub nodes: u64,
    /// Relaxations solved by heuristics and polishing.
    pub heuristic_solves: u64,
    /// Iteration-limited child solves of strong branching.
    pub strong_solves: u64,
    /// Wall-clock time of the whole solve.
    pub time: Duration,
    /// Time until the first feasible point was known.
    pub time_to_first_incumbent: Option<Duration>,
    /// What presolve did.
    pub presolve: PresolveStats,
    /// Relaxations solved only to reduced accuracy.
    pub inaccurate_solves: u64,
    /// Relaxations the interior-point solver gave up on.
    pub failed_solves: u64,
    /// Iterations of the relaxation solver summed over the tree's node solves.
    pub lp_iterations: u64,
    /// Conflict rows learnt in the tree ([`conflict`]).
    pub conflicts: u64,
    /// Tree nodes pruned by a conflict row without a relaxation solve.
    pub conflict_prunes: u64,
    /// How the incumbent and the bound moved: one entry each time either improved, in order.
    pub progress: Vec<Progress>,
}

/// A live observer of a search's [`Progress`] ([`solve_observed`]).
pub type Observer<'a> = &'a dyn Fn(&Progress);

/// A moment of the search at which the incumbent or the proven bound improved.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Progress {
    /// Seconds since the solve started.
    pub seconds: f64,
    /// Tree nodes solved so far.
    pub nodes: u64,
    /// Incumbent objective (+∞ before the first).
    pub objective: f64,
    /// Proven lower bound (−∞ before the root is solved).
    pub bound: f64,
}

impl Outcome {
    fn without_point(status: Status, started: Instant) -> Self {
        Self {
            status,
            x: None,
            objective: f64::INFINITY,
            bound: f64::NEG_INFINITY,
            gap: f64::INFINITY,
            nodes: 0,
            heuristic_solves: 0,
            strong_solves: 0,
            time: started.elapsed(),
            time_to_first_incumbent: None,
            presolve: PresolveStats::default(),
            inaccurate_solves: 0,
            failed_solves: 0,
            lp_iterations: 0,
            conflicts: 0,
            conflict_prunes: 0,
            progress: Vec::new(),
        }
    }

    /// Where the solve first had a relative gap (objective − bound) / max(|objective|, 1e-9)
    /// of at most `gap`: the first [`Outcome::progress`] entry within it, else the end of a
    /// solve whose final [`Outcome::gap`] is within it (the last entry can miss it by rounding
    /// after the final polish); `None` when the gap never got there.
    pub fn reached_gap(&self, gap: f64) -> Option<Progress> {
        let within = |objective: f64, bound: f64| {
            objective.is_finite() && (objective - bound) / objective.abs().max(1e-9) <= gap
        };
        self.progress
            .iter()
            .find(|p| within(p.objective, p.bound))
            .copied()
            .or_else(|| {
                (self.x.is_some() && self.gap <= gap).then_some(Progress {
                    seconds: self.time.as_secs_f64(),
                    nodes: self.nodes,
                    objective: self.objective,
                    bound: self.bound,
                })
            })
    }

    /// The diagnostic to show the user when the solve failed to produce a plan.
    pub fn diagnostic(&self) -> Option<Diagnostic> {
        let d = match &self.status {
            Status::Optimal
            | Status::FeasibleWithGap
            | Status::NodeLimit { incumbent: true }
            | Status::TimeLimit { incumbent: true } => return None,
            Status::Infeasible => Diagnostic::error(
                codes::E0603_INFEASIBLE,
                "no plan satisfies the specification over the horizon",
            )
            .with_help("lengthen the horizon, widen the time windows or relax the input bounds"),
            Status::Unbounded => {
                Diagnostic::error(codes::E0604_UNBOUNDED, "the objective is unbounded below")
                    .with_help("bound every state and input the objective depends on")
            }
            Status::NumericalTrouble { what } => Diagnostic::error(
                codes::E0605_NUMERICAL,
                format!("the interior-point solver failed: {what}"),
            )
            .with_help(
                "rescale the regions and bounds to similar magnitudes or reduce big-M values",
            ),
            Status::Invalid { what } => {
                Diagnostic::error(codes::E0602_INVALID_MODEL, format!("invalid model: {what}"))
                    .with_help("this is a bug in mtlc if the model came from `mtlc synth`")
            }
            Status::NodeLimit { incumbent: false } | Status::TimeLimit { incumbent: false } => {
                Diagnostic::error(
                    codes::E0606_LIMIT,
                    format!("the solver stopped ({}) before finding a plan", self.status),
                )
                .with_help("raise the node or time limit, or shorten the horizon")
            }
        };
        Some(d)
    }

    /// A warning when some relaxations reached only reduced accuracy (the point and bound are
    /// then less certain than the tolerances say).
    pub fn accuracy_warning(&self) -> Option<Diagnostic> {
        (self.inaccurate_solves > 0).then(|| {
            Diagnostic::warning(
                codes::W0605_INACCURATE,
                format!(
                    "{} relaxations were solved only to reduced accuracy",
                    self.inaccurate_solves
                ),
            )
            .with_help(
                "rescale the regions and bounds to similar magnitudes or reduce big-M values",
            )
        })
    }
}

impl fmt::Display for Outcome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "status: {}", self.status)?;
        if self.x.is_some() {
            writeln!(f, "objective: {:.6}", self.objective)?;
            writeln!(f, "bound: {:.6}", self.bound)?;
            writeln!(f, "gap: {:.4}%", 100.0 * self.gap)?;
        }
        writeln!(f, "nodes: {}", self.nodes)?;
        write!(f, "time: {:.3} s", self.time.as_secs_f64())
    }
}

fn check_expr(model: &Model, e: &LinExpr, what: &str) -> Result<(), String> {
    let n = model.vars.len();
    for (v, c) in e.terms() {
        if v.index() >= n {
            return Err(format!("{what} refers to variable {} of {n}", v.index()));
        }
        if !c.is_finite() {
            return Err(format!("{what} has a non-finite coefficient"));
        }
    }
    if e.constant_part().is_finite() {
        Ok(())
    } else {
        Err(format!("{what} has a non-finite constant"))
    }
}

/// Checks indices, finiteness and bounds; the message names the first defect.
fn validate(model: &Model) -> Result<(), String> {
    for var in &model.vars {
        if var.lo.is_nan() || var.hi.is_nan() || var.lo > var.hi {
            return Err(format!(
                "variable `{}` has empty or undefined bounds",
                var.name
            ));
        }
        if var.lo == f64::INFINITY || var.hi == f64::NEG_INFINITY {
            return Err(format!(
                "variable `{}` has an infinite bound on the wrong side",
                var.name
            ));
        }
        if var.kind == VarKind::Binary && (var.hi < 0.0 || var.lo > 1.0) {
            return Err(format!("binary `{}` has bounds outside [0, 1]", var.name));
        }
    }
    for row in &model.rows {
        check_expr(model, &row.expr, &format!("row `{}`", row.name))?;
        if !row.rhs.is_finite() {
            return Err(format!(
                "row `{}` has a non-finite right-hand side",
                row.name
            ));
        }
    }
    for cone in &model.cones {
        let what = format!("cone `{}`", cone.name);
        check_expr(model, &cone.t, &what)?;
        for x in &cone.xs {
            check_expr(model, x, &what)?;
        }
    }
    check_expr(model, &model.objective.linear, "the objective")?;
    for (a, b, q) in &model.objective.quadratic {
        if a.index() >= model.vars.len() || b.index() >= model.vars.len() || !q.is_finite() {
            return Err("a quadratic objective term is out of range or non-finite".into());
        }
    }
    Ok(())
}

/// Solves `model` (minimisation) by branch-and-bound; `start`, if given, is a point indexed
/// like the model's variables whose binaries seed the first incumbent. Never panics: a
/// malformed model gives [`Status::Invalid`], solver failures [`Status::NumericalTrouble`].
pub fn solve(model: &Model, settings: &Settings, start: Option<&[f64]>) -> Outcome {
    solve_observed(model, settings, start, None)
}

/// [`solve`] that also hands each [`Progress`] entry of the main search to `observe` as it is
/// recorded (a live display of the incumbent and the bound); the heuristics' sub-solves are
/// not observed. The observer cannot change the result.
pub fn solve_observed(
    model: &Model,
    settings: &Settings,
    start: Option<&[f64]>,
    observe: Option<Observer<'_>>,
) -> Outcome {
    let started = Instant::now();
    if let Err(what) = validate(model) {
        return Outcome::without_point(Status::Invalid { what }, started);
    }
    let pre = match presolve::presolve(model, settings.presolve, settings.lift_rows) {
        Ok(p) => p,
        Err(_) => {
            return Outcome {
                bound: f64::INFINITY,
                ..Outcome::without_point(Status::Infeasible, started)
            };
        }
    };
    if pre.model.vars.is_empty() {
        let x = pre.expand(&[]);
        let objective = objective_value(model, &x);
        return Outcome {
            x: Some(x),
            objective,
            bound: objective,
            gap: 0.0,
            time_to_first_incumbent: Some(started.elapsed()),
            presolve: pre.stats,
            ..Outcome::without_point(Status::Optimal, started)
        };
    }
    if pre.model.is_linear() {
        match lp::Simplex::new(&pre.model) {
            Ok(relax) => run(model, &pre, relax, settings, (start, observe), started),
            Err(what) => Outcome::without_point(Status::NumericalTrouble { what }, started),
        }
    } else {
        match clarabel::ClarabelRelaxation::new(
            &pre.model,
            settings.tree_tol,
            settings.max_ipm_iterations,
        ) {
            Ok(relax) => run(model, &pre, relax, settings, (start, observe), started),
            Err(d) => {
                let what = d.message;
                Outcome::without_point(Status::NumericalTrouble { what }, started)
            }
        }
    }
}

/// The search after presolve, on the relaxation engine `relax` chosen for the model's class.
fn run<R: Relaxation>(
    model: &Model,
    pre: &Presolved,
    mut relax: R,
    settings: &Settings,
    (start, observe): (Option<&[f64]>, Option<Observer<'_>>),
    started: Instant,
) -> Outcome {
    let propagator = Propagator::new(&pre.model);
    let order = heuristics::time_order(&pre.model);
    let deadline = settings.time_limit.and_then(|t| started.checked_add(t));
    relax.set_deadline(deadline);
    let improve = |inc: Incumbent, guide: Option<&[f64]>, changed: bool| {
        let hood = lns::Guided {
            guide,
            sweep: changed,
        };
        lns::improve(
            &pre.model,
            &order,
            inc,
            settings,
            lns::DEFAULT,
            hood,
            deadline,
        )
    };
    let construct =
        || lns::relax_and_fix(&pre.model, &order, settings, lns::RELAX_AND_FIX, deadline);
    let problem = bnb::Problem {
        lo: pre.model.vars.iter().map(|v| v.lo).collect(),
        hi: pre.model.vars.iter().map(|v| v.hi).collect(),
        binaries: (0..pre.model.vars.len())
            .filter(|&j| pre.model.vars[j].kind == VarKind::Binary)
            .collect(),
        propagator: settings.presolve.then_some(&propagator),
        order: order.clone(),
        improve: settings.lns.then_some(&improve as bnb::Improve<'_>),
        construct: settings
            .lns
            .then_some(&construct as &dyn Fn() -> (Option<Incumbent>, u64)),
        observe,
    };

    let mut heuristic_solves = 0;
    let first = start.and_then(|x| {
        let checked = is_feasible(model, x, START_TOL).then(|| Incumbent {
            x: pre.restrict(x),
            objective: objective_value(model, x),
        });
        heuristic_solves += 1;
        let polished = polish(
            &mut relax,
            &problem.lo,
            &problem.hi,
            &problem.binaries,
            &pre.restrict(x),
            problem.propagator,
        );
        match (checked, polished) {
            (Some(a), Some(b)) => Some(if b.objective < a.objective { b } else { a }),
            (a, b) => a.or(b),
        }
    });

    let out = bnb::search(&mut relax, &problem, settings, first, started);
    let incumbent = out.incumbent.map(|inc| {
        final_polish(
            pre,
            &problem,
            (settings, deadline),
            inc,
            &mut heuristic_solves,
        )
    });
    let x = incumbent.map(|inc| pre.expand(&inc.x));
    let objective = x
        .as_ref()
        .map_or(f64::INFINITY, |x| objective_value(model, x));
    let bound = out.bound.min(objective);
    let gap = if x.is_some() {
        (objective - bound).max(0.0) / objective.abs().max(1e-9)
    } else {
        f64::INFINITY
    };
    Outcome {
        status: out.status,
        x,
        objective,
        bound,
        gap,
        nodes: out.nodes,
        heuristic_solves: heuristic_solves + out.heuristic_solves,
        strong_solves: out.strong_solves,
        time: started.elapsed(),
        time_to_first_incumbent: out.time_to_first_incumbent,
        presolve: pre.stats,
        inaccurate_solves: out.inaccurate_solves,
        failed_solves: out.failed_solves,
        lp_iterations: out.lp_iterations,
        conflicts: out.conflicts,
        conflict_prunes: out.conflict_prunes,
        progress: out.progress,
    }
}

/// Node limit of [`complete`]: with the inputs held the binaries are mostly implied, so a
/// completion that needs more than a few nodes is not worth its time.
const COMPLETE_NODES: u64 = 20;

/// Completes a partial point into a feasible point of `model`, for use as the start of
/// [`solve`]: the variables in `fixed` are held at their values (clamped into their bounds)
/// and a short search (at most 20 nodes, within `settings`' time limit) finds the rest.
/// `None` when the held values leave no feasible point or the search found none. In the closed
/// loop `fixed` is the shifted previous plan's inputs.
pub fn complete(model: &Model, fixed: &[(VarId, f64)], settings: &Settings) -> Option<Vec<f64>> {
    let mut held = model.clone();
    for &(v, value) in fixed {
        let var = held.vars.get_mut(v.index())?;
        let value = value.clamp(var.lo, var.hi);
        if !value.is_finite() {
            return None;
        }
        var.lo = value;
        var.hi = value;
    }
    let short = Settings {
        node_limit: COMPLETE_NODES,
        rel_gap: 1.0,
        lns: false,
        verbosity: 0,
        ..settings.clone()
    };
    let out = solve(&held, &short, None);
    out.status.has_incumbent().then_some(out.x).flatten()
}

/// Re-solves the continuous part at `settings.final_tol` with the incumbent's binaries fixed;
/// keeps the incumbent when that fails, is worse or runs into `deadline`.
fn final_polish(
    pre: &Presolved,
    problem: &bnb::Problem<'_>,
    (settings, deadline): (&Settings, Option<Instant>),
    inc: Incumbent,
    solves: &mut u64,
) -> Incumbent {
    let mut lo = problem.lo.clone();
    let mut hi = problem.hi.clone();
    for &j in &problem.binaries {
        lo[j] = inc.x[j];
        hi[j] = inc.x[j];
    }
    let out = if pre.model.is_linear() {
        let Ok(mut exact) = lp::Simplex::new(&pre.model) else {
            return inc;
        };
        exact.set_deadline(deadline);
        exact.solve(&lo, &hi)
    } else {
        let Ok(mut tight) = clarabel::ClarabelRelaxation::new(
            &pre.model,
            settings.final_tol,
            settings.max_ipm_iterations,
        ) else {
            return inc;
        };
        tight.set_deadline(deadline);
        tight.solve(&lo, &hi)
    };
    *solves += 1;
    let slack = gap_slack(settings, inc.objective);
    if out.status == RelaxStatus::Optimal && out.objective <= inc.objective + slack {
        let mut x = out.x;
        for &j in &problem.binaries {
            x[j] = inc.x[j];
        }
        Incumbent {
            x,
            objective: out.objective,
        }
    } else {
        inc
    }
}

/// How much worse than the tree's incumbent the tight polish may come out (tree tolerance).
fn gap_slack(settings: &Settings, objective: f64) -> f64 {
    10.0 * settings.tree_tol * (1.0 + objective.abs())
}
