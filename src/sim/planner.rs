//! The relay planner interface of Algorithm 1 (MILP-sol in the paper), and two trivial planners.
//!
//! Consumes: a [`PlanRequest`] (step, relay state, trace so far, predicted explorer estimates,
//! warm start). Produces: a [`Plan`] of N relay inputs with solver statistics, or a
//! [`PlanFailure`]. The integrator implements [`Planner`] with the encoder and branch-and-bound.

use nalgebra::DVector;

use super::trace::Trace;

/// What the planner is asked at a (re-)solve.
#[derive(Clone, Copy, Debug)]
pub struct PlanRequest<'a> {
    /// The current step ℓ.
    pub step: usize,
    /// The sampling period T_s.
    pub ts: f64,
    /// The horizon N: the plan must have exactly N inputs.
    pub horizon: usize,
    /// Width of one relay input.
    pub n_inputs: usize,
    /// The relay state x₀^ℓ.
    pub relay_state: &'a DVector<f64>,
    /// The trace recorded so far (rows 0..=ℓ; row ℓ has the pre-reset estimates).
    pub trace: &'a Trace,
    /// Per explorer, the estimated outputs ŷᵢ^{ℓ+q} for q = 0..=N, from the post-reset estimates.
    pub predicted: &'a [Vec<DVector<f64>>],
    /// Per explorer, whether it was serviced at ℓ.
    pub serviced: &'a [bool],
    /// The previous plan shifted by ℓ − ℓ* (its inputs for steps ℓ, ℓ+1, …), if any remain.
    pub warm_start: Option<&'a [DVector<f64>]>,
}

/// What ended a solve: a proof, or which of the work limits bound. Written to `solves.csv`,
/// `summary.json` and the text reports, so a run says whether its plans are proven or cut
/// short, and by which limit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StoppedBy {
    /// The solver proved its answer: optimal within the gap, or infeasible (also when the
    /// encoder proved the history violates the spec).
    #[default]
    Proven,
    /// The node limit (a count of work: the same input stops at the same node on any machine).
    NodeLimit,
    /// The wall-clock time limit (results then depend on the machine's speed and load).
    TimeLimit,
    /// Anything else: numerical trouble, nodes lost to it, a malformed plan, no solver.
    Other,
}

impl StoppedBy {
    /// The snake-case name (`proven`, `node_limit`, `time_limit`, `other`).
    pub fn as_str(self) -> &'static str {
        match self {
            StoppedBy::Proven => "proven",
            StoppedBy::NodeLimit => "node_limit",
            StoppedBy::TimeLimit => "time_limit",
            StoppedBy::Other => "other",
        }
    }
}

/// How a solve ended, in one vocabulary for both solver backends and the planner around them.
/// Written (snake case: `optimal`, `node_limit`, …) to `solves.csv`, `summary.json`, the text
/// and JSON reports and the Python dicts; the names are those the outputs used before the
/// status was typed, so no file changed.
///
/// The built-in solver ([`crate::solve::Status`]) and HiGHS map into the first twelve
/// (`synth::solver`); the planner adds `violated` and `encode_error`, the simulator
/// `malformed`, and [`ZeroPlanner`] `zero`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SolveStatus {
    /// Optimal within the gap.
    #[default]
    Optimal,
    /// The built-in tree was exhausted but nodes were lost to numerical failures, so the bound
    /// does not prove the gap.
    FeasibleWithGap,
    /// Proven infeasible.
    Infeasible,
    /// HiGHS proved the model infeasible or unbounded without saying which.
    InfeasibleOrUnbounded,
    /// The node limit was reached (with or without a plan: see the verdict).
    NodeLimit,
    /// The wall-clock limit was reached (with or without a plan).
    TimeLimit,
    /// The relaxation is unbounded below.
    Unbounded,
    /// The built-in solver's relaxations failed beyond recovery.
    NumericalTrouble,
    /// The model was malformed (non-finite data, empty bounds).
    InvalidModel,
    /// HiGHS ended with a status outside the ones above.
    Other,
    /// HiGHS refused the model or an option before solving.
    HighsError,
    /// The HiGHS backend was asked for but not built in (feature `highs`).
    Unavailable,
    /// The encoder proved the recorded history violates the spec: no solve was run.
    Violated,
    /// The encoder failed (no model to solve).
    EncodeError,
    /// The planner returned a plan of the wrong shape (the simulator's check).
    Malformed,
    /// [`ZeroPlanner`]'s plan.
    Zero,
}

impl SolveStatus {
    /// The snake-case name, as written to every output.
    pub fn as_str(self) -> &'static str {
        match self {
            SolveStatus::Optimal => "optimal",
            SolveStatus::FeasibleWithGap => "feasible_with_gap",
            SolveStatus::Infeasible => "infeasible",
            SolveStatus::InfeasibleOrUnbounded => "infeasible_or_unbounded",
            SolveStatus::NodeLimit => "node_limit",
            SolveStatus::TimeLimit => "time_limit",
            SolveStatus::Unbounded => "unbounded",
            SolveStatus::NumericalTrouble => "numerical_trouble",
            SolveStatus::InvalidModel => "invalid_model",
            SolveStatus::Other => "other",
            SolveStatus::HighsError => "highs_error",
            SolveStatus::Unavailable => "unavailable",
            SolveStatus::Violated => "violated",
            SolveStatus::EncodeError => "encode_error",
            SolveStatus::Malformed => "malformed",
            SolveStatus::Zero => "zero",
        }
    }

    /// Every status, in declaration order (for tests of the names).
    pub const ALL: [SolveStatus; 16] = [
        SolveStatus::Optimal,
        SolveStatus::FeasibleWithGap,
        SolveStatus::Infeasible,
        SolveStatus::InfeasibleOrUnbounded,
        SolveStatus::NodeLimit,
        SolveStatus::TimeLimit,
        SolveStatus::Unbounded,
        SolveStatus::NumericalTrouble,
        SolveStatus::InvalidModel,
        SolveStatus::Other,
        SolveStatus::HighsError,
        SolveStatus::Unavailable,
        SolveStatus::Violated,
        SolveStatus::EncodeError,
        SolveStatus::Malformed,
        SolveStatus::Zero,
    ];
}

impl std::fmt::Display for SolveStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Statistics of one solve, recorded in the solve log.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct SolveStats {
    /// How the solve ended.
    pub status: SolveStatus,
    /// What ended the solve.
    pub stopped_by: StoppedBy,
    /// Objective value, if the solver reports one.
    pub objective: Option<f64>,
    /// Branch-and-bound nodes explored.
    pub nodes: u64,
    /// Wall-clock seconds spent (the only field that may differ between identical runs).
    pub seconds: f64,
    /// HiGHS only: with presolve it found the model infeasible, and the solve is that of a
    /// second run with presolve off.
    pub presolve_retried: bool,
}

/// A plan: the relay inputs u₀^{ℓ+q}, q = 0..N−1.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// Exactly N inputs, each of the relay's input width.
    pub inputs: Vec<DVector<f64>>,
    /// Solver statistics.
    pub stats: SolveStats,
}

/// Why the planner produced no plan.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PlanFailure {
    /// Lowercase explanation without final period.
    pub message: String,
    /// How the failed solve ended, e.g. `infeasible` or `node_limit`.
    pub status: SolveStatus,
    /// What ended the failed solve.
    pub stopped_by: StoppedBy,
}

/// Computes relay inputs over the horizon (line 3 and line 8 of Algorithm 1).
pub trait Planner {
    /// Plans N inputs from the request.
    fn plan(&mut self, req: &PlanRequest<'_>) -> Result<Plan, PlanFailure>;

    /// Whether the trace recorded so far already decides the spec: `Some(true)` when it is
    /// strongly satisfied, `Some(false)` when it is not even weakly satisfied, `None` while
    /// open or when the planner does not know. Asked only under
    /// [`super::SimSetup::stop_when_decided`].
    fn decided(&mut self, _trace: &Trace) -> Option<bool> {
        None
    }
}

/// Always plans zero inputs.
#[derive(Clone, Copy, Debug, Default)]
pub struct ZeroPlanner;

impl Planner for ZeroPlanner {
    fn plan(&mut self, req: &PlanRequest<'_>) -> Result<Plan, PlanFailure> {
        Ok(Plan {
            inputs: vec![DVector::zeros(req.n_inputs); req.horizon],
            stats: SolveStats {
                status: SolveStatus::Zero,
                stopped_by: StoppedBy::Other,
                objective: Some(0.0),
                nodes: 0,
                seconds: 0.0,
                presolve_retried: false,
            },
        })
    }
}

/// A planner made of a closure.
pub struct FnPlanner<F>(pub F);

impl<F> Planner for FnPlanner<F>
where
    F: FnMut(&PlanRequest<'_>) -> Result<Plan, PlanFailure>,
{
    fn plan(&mut self, req: &PlanRequest<'_>) -> Result<Plan, PlanFailure> {
        (self.0)(req)
    }
}

#[cfg(test)]
mod tests {
    use super::SolveStatus;

    /// The serialised name (JSON, `summary.json`) and the text name (`solves.csv`, reports)
    /// are the same snake-case word, and no two statuses share one.
    #[test]
    fn status_names_agree_and_are_distinct() {
        let mut seen = std::collections::BTreeSet::new();
        for s in SolveStatus::ALL {
            let json = serde_json::to_value(s).expect("a unit variant serialises");
            assert_eq!(json, serde_json::Value::from(s.as_str()), "{s:?}");
            assert_eq!(s.to_string(), s.as_str());
            assert!(seen.insert(s.as_str()), "{s:?} repeats a name");
        }
    }
}
