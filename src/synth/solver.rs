//! One interface over the built-in branch-and-bound and the HiGHS backend.
//!
//! Consumes: a [`Model`], the [`SynthOptions`] (solver, gap, node and time limits) and an
//! optional start point. Produces: a [`Solved`] — a coarse [`Verdict`], the [`SolveStatus`]
//! both backends map into, what stopped it ([`StoppedBy`]: a proof or which limit), the point, objective, bound,
//! gap, nodes and time — and, when there is no point, the diagnostic to show.

use std::fmt::Write as _;

use crate::diag::{Diagnostic, codes};
use crate::milp::Model;
pub use crate::sim::{SolveStatus, StoppedBy};
use crate::solve::{self, Settings, Status};

use super::SynthOptions;

/// Which solver plans.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolverKind {
    /// The built-in branch-and-bound (`crate::solve`): dual simplex node relaxations, Clarabel for
    /// cones.
    Bnb,
    /// HiGHS (linear models only; needs the `highs` feature).
    Highs,
}

/// What a solve means for the caller.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// A plan within the gap.
    Optimal,
    /// A feasible plan, optimality not proven (a limit was reached or nodes were lost).
    Feasible,
    /// No plan exists.
    Infeasible,
    /// The solver gave no plan for another reason (limits, numerical trouble, bad model).
    Failed,
}

/// The result of [`solve_model`].
#[derive(Clone, Debug, PartialEq)]
pub struct Solved {
    /// Coarse verdict.
    pub verdict: Verdict,
    /// How the solve ended, in the vocabulary shared by both backends (written snake case:
    /// `optimal`, `node_limit`, `infeasible`, …).
    pub status: SolveStatus,
    /// What ended the solve: a proof, the node limit or the time limit.
    pub stopped_by: StoppedBy,
    /// The point, indexed like the model's variables.
    pub x: Option<Vec<f64>>,
    /// Objective at `x`.
    pub objective: Option<f64>,
    /// Proven lower bound.
    pub bound: Option<f64>,
    /// Relative gap.
    pub gap: Option<f64>,
    /// Branch-and-bound nodes.
    pub nodes: u64,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// The diagnostic when there is no point.
    pub diagnostic: Option<Diagnostic>,
    /// HiGHS only: with presolve it found the model infeasible (or infeasible or unbounded), so
    /// the model was solved again with presolve off and this is that second run's result
    /// (`highs::HighsOutcome::presolve_retried`).
    pub presolve_retried: bool,
}

impl Solved {
    /// The encoder already proved the spec unsatisfiable (E0405): no solve was run.
    pub fn infeasible_by_encoder() -> Self {
        Self {
            verdict: Verdict::Infeasible,
            status: SolveStatus::Infeasible,
            stopped_by: StoppedBy::Proven,
            x: None,
            objective: None,
            bound: None,
            gap: None,
            nodes: 0,
            seconds: 0.0,
            diagnostic: None,
            presolve_retried: false,
        }
    }

    /// `status`, `stopped by`, `objective`, `gap`, `nodes` and `time` lines, and after
    /// `stopped by` a `presolve:` line when HiGHS re-solved with presolve off.
    pub fn render_text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "status: {}", self.status);
        let _ = writeln!(s, "stopped by: {}", self.stopped_by.as_str());
        if self.presolve_retried {
            let _ = writeln!(
                s,
                "presolve: infeasible with HiGHS's presolve; re-solved with presolve off"
            );
        }
        if let Some(o) = self.objective {
            let _ = writeln!(s, "objective: {o:.6}");
        }
        if let Some(g) = self.gap.filter(|g| g.is_finite()) {
            let _ = writeln!(s, "gap: {:.4}%", 100.0 * g);
        }
        let _ = writeln!(s, "nodes: {}", self.nodes);
        let _ = writeln!(s, "time: {:.3} s", self.seconds);
        s
    }

    /// The same fields as JSON.
    pub fn to_json(&self) -> serde_json::Value {
        let num = |v: Option<f64>| v.map(crate::ir::print::json_number);
        serde_json::json!({
            "verdict": self.verdict,
            "status": self.status,
            "stopped_by": self.stopped_by,
            "objective": num(self.objective),
            "bound": num(self.bound),
            "gap": num(self.gap),
            "nodes": self.nodes,
            "seconds": self.seconds,
            "presolve_retried": self.presolve_retried,
        })
    }
}

/// The shared status of a built-in solve that ended with `s`.
pub fn status_of(s: &Status) -> SolveStatus {
    match s {
        Status::Optimal => SolveStatus::Optimal,
        Status::FeasibleWithGap => SolveStatus::FeasibleWithGap,
        Status::Infeasible => SolveStatus::Infeasible,
        Status::NodeLimit { .. } => SolveStatus::NodeLimit,
        Status::TimeLimit { .. } => SolveStatus::TimeLimit,
        Status::Unbounded => SolveStatus::Unbounded,
        Status::NumericalTrouble { .. } => SolveStatus::NumericalTrouble,
        Status::Invalid { .. } => SolveStatus::InvalidModel,
    }
}

/// Solves `model` with the solver of `opts`; `start` seeds the built-in solver's incumbent.
pub fn solve_model(model: &Model, opts: &SynthOptions, start: Option<&[f64]>) -> Solved {
    solve_model_observed(model, opts, start, None)
}

/// [`solve_model`] that hands the built-in solver's progress (each improvement of the
/// incumbent or the bound) to `observe` as it happens; HiGHS solves are not observed.
pub fn solve_model_observed(
    model: &Model,
    opts: &SynthOptions,
    start: Option<&[f64]>,
    observe: Option<solve::Observer<'_>>,
) -> Solved {
    match opts.solver {
        SolverKind::Bnb => solve_bnb(model, opts, start, observe),
        SolverKind::Highs => solve_highs(model, opts),
    }
}

/// What ended a built-in solve with `status`.
fn stopped_by(status: &Status) -> StoppedBy {
    match status {
        Status::Optimal | Status::Infeasible => StoppedBy::Proven,
        Status::NodeLimit { .. } => StoppedBy::NodeLimit,
        Status::TimeLimit { .. } => StoppedBy::TimeLimit,
        Status::FeasibleWithGap
        | Status::Unbounded
        | Status::NumericalTrouble { .. }
        | Status::Invalid { .. } => StoppedBy::Other,
    }
}

fn solve_bnb(
    model: &Model,
    opts: &SynthOptions,
    start: Option<&[f64]>,
    observe: Option<solve::Observer<'_>>,
) -> Solved {
    let settings = Settings {
        rel_gap: opts.rel_gap,
        node_limit: opts.node_limit,
        time_limit: opts.time_limit,
        verbosity: opts.solver_log,
        lns: opts.lns,
        ..Settings::default()
    };
    let out = solve::solve_observed(model, &settings, start, observe);
    let verdict = match &out.status {
        Status::Optimal => Verdict::Optimal,
        Status::Infeasible => Verdict::Infeasible,
        s if s.has_incumbent() => Verdict::Feasible,
        _ => Verdict::Failed,
    };
    let has_x = out.x.is_some();
    Solved {
        verdict,
        status: status_of(&out.status),
        stopped_by: stopped_by(&out.status),
        diagnostic: out.diagnostic(),
        objective: has_x.then_some(out.objective),
        bound: Some(out.bound).filter(|b| b.is_finite()),
        gap: has_x.then_some(out.gap),
        nodes: out.nodes,
        seconds: out.time.as_secs_f64(),
        x: out.x,
        presolve_retried: false,
    }
}

#[cfg(feature = "highs")]
fn solve_highs(model: &Model, opts: &SynthOptions) -> Solved {
    use crate::highs::{self, HighsOptions, HighsStatus};
    let ho = HighsOptions {
        time_limit: opts.time_limit.map(|d| d.as_secs_f64()),
        node_limit: Some(opts.node_limit),
        mip_rel_gap: Some(opts.rel_gap),
        ..HighsOptions::default()
    };
    let out = match highs::solve(model, &ho) {
        Ok(o) => o,
        Err(d) => return failed(SolveStatus::HighsError, d),
    };
    let found = |yes: bool| {
        if yes {
            Verdict::Feasible
        } else {
            Verdict::Failed
        }
    };
    let (verdict, status, stopped_by) = match out.status {
        HighsStatus::Optimal => (Verdict::Optimal, SolveStatus::Optimal, StoppedBy::Proven),
        HighsStatus::Infeasible => (
            Verdict::Infeasible,
            SolveStatus::Infeasible,
            StoppedBy::Proven,
        ),
        HighsStatus::Unbounded => (Verdict::Failed, SolveStatus::Unbounded, StoppedBy::Other),
        HighsStatus::InfeasibleOrUnbounded => (
            Verdict::Infeasible,
            SolveStatus::InfeasibleOrUnbounded,
            StoppedBy::Proven,
        ),
        HighsStatus::TimeLimit { has_solution } => (
            found(has_solution),
            SolveStatus::TimeLimit,
            StoppedBy::TimeLimit,
        ),
        HighsStatus::NodeLimit { has_solution } => (
            found(has_solution),
            SolveStatus::NodeLimit,
            StoppedBy::NodeLimit,
        ),
        HighsStatus::Other(_) => (found(out.x.is_some()), SolveStatus::Other, StoppedBy::Other),
    };
    let retried = if out.presolve_retried {
        " (infeasible with presolve, then re-solved with presolve off)"
    } else {
        ""
    };
    let diagnostic = match verdict {
        Verdict::Optimal | Verdict::Feasible => None,
        Verdict::Infeasible => Some(infeasible()),
        Verdict::Failed => Some(
            Diagnostic::error(
                codes::E0673_SOLVER_FAILED,
                format!("HiGHS stopped (`{status}`) without a plan{retried}"),
            )
            .with_help("raise `--node-limit`, shorten the horizon or try `--solver bnb`"),
        ),
    };
    Solved {
        verdict,
        status,
        stopped_by,
        x: out.x,
        objective: out.objective,
        bound: out.bound,
        gap: out.gap,
        nodes: 0,
        seconds: out.time.as_secs_f64(),
        diagnostic,
        presolve_retried: out.presolve_retried,
    }
}

/// E0603 for a model HiGHS found infeasible: always after the re-solve with presolve off.
#[cfg(feature = "highs")]
fn infeasible() -> Diagnostic {
    Diagnostic::error(
        codes::E0603_INFEASIBLE,
        format!("no plan satisfies the specification over the horizon{PRESOLVE_RETRIED}"),
    )
    .with_help("lengthen the horizon, widen the time windows or relax the input bounds")
}

/// What E0603 adds when HiGHS found the model infeasible ([`Solved::presolve_retried`]).
pub(super) const PRESOLVE_RETRIED: &str =
    " (HiGHS found no plan with presolve on, nor with presolve off)";

#[cfg(not(feature = "highs"))]
fn solve_highs(_model: &Model, _opts: &SynthOptions) -> Solved {
    failed(
        SolveStatus::Unavailable,
        Diagnostic::error(
            codes::E0674_NO_HIGHS,
            "this `mtlc` was built without the HiGHS backend",
        )
        .with_help("rebuild with `cargo build --features highs` or use `--solver bnb`"),
    )
}

fn failed(status: SolveStatus, d: Diagnostic) -> Solved {
    Solved {
        verdict: Verdict::Failed,
        status,
        stopped_by: StoppedBy::Other,
        x: None,
        objective: None,
        bound: None,
        gap: None,
        nodes: 0,
        seconds: 0.0,
        diagnostic: Some(d),
        presolve_retried: false,
    }
}
