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

/// Statistics of one solve, recorded in the solve log.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct SolveStats {
    /// Solver status, e.g. `optimal`.
    pub status: String,
    /// What ended the solve.
    pub stopped_by: StoppedBy,
    /// Objective value, if the solver reports one.
    pub objective: Option<f64>,
    /// Branch-and-bound nodes explored.
    pub nodes: u64,
    /// Wall-clock seconds spent (the only field that may differ between identical runs).
    pub seconds: f64,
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
    /// Solver status, e.g. `infeasible` or `node_limit`.
    pub status: String,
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
                status: "zero".to_owned(),
                stopped_by: StoppedBy::Other,
                objective: Some(0.0),
                nodes: 0,
                seconds: 0.0,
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
