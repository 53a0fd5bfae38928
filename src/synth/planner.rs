//! The receding-horizon planner of the closed loop (MILP-sol of Algorithm 1).
//!
//! Consumes: [`PlanRequest`]s from [`sim::run`] (step ℓ, relay state, trace so far, predicted
//! estimates). Produces: [`Plan`]s — the N relay inputs of the solved progressed spec
//! `[φ]^ℓ₀` with the solve's statistics — or [`PlanFailure`]s naming the solver status and, when
//! the encoder finds one, the conjunct of φ that the history already violates.
//!
//! Warm start: the request's shifted previous plan gives the inputs of the first steps; the
//! built-in solver's [`crate::solve::complete`] holds them and finds the tail's inputs, the
//! literals and the epigraph variables, and the result seeds the solve's incumbent (the
//! fix-and-propagate dive is then skipped and the neighbourhood search starts from it). When
//! the shifted plan cannot be completed — a reset moved an explorer's estimate, or a new
//! obligation enters the horizon — the solve starts cold. Both steps are deterministic.

use nalgebra::DVector;

use super::solver::{SolverKind, Verdict};
use super::{EncodeAt, SynthOptions, encode_at, extract_inputs, history_of_trace, solve_model};
use crate::analysis::Analysed;
use crate::diag::{Diagnostic, Diagnostics, codes};
use crate::ir::{FormulaId, Mission, SpecId};
use crate::milp::VarId;
use crate::milp::encode::Encoded;
use crate::semantics::progress::formula_text;
use crate::sim::{self, Plan, PlanFailure, PlanRequest, SolveStats};
use crate::solve::{self, Settings};

/// Plans the relay with the encoder and the chosen solver.
pub struct MissionPlanner<'a> {
    analysed: &'a Analysed,
    spec: SpecId,
    opts: SynthOptions,
}

impl<'a> MissionPlanner<'a> {
    /// A planner of `spec` in `analysed` with `opts` (its horizon is taken from the requests).
    pub fn new(analysed: &'a Analysed, spec: SpecId, opts: SynthOptions) -> Self {
        Self {
            analysed,
            spec,
            opts,
        }
    }
}

/// The shifted previous plan completed into a start point of `enc.model` (see the module
/// docs).
fn warm_start(enc: &Encoded, shifted: &[DVector<f64>], opts: &SynthOptions) -> Option<Vec<f64>> {
    let fixed: Vec<(VarId, f64)> = enc
        .u
        .iter()
        .zip(shifted)
        .flat_map(|(vars, u)| vars.iter().copied().zip(u.iter().copied()))
        .collect();
    let settings = Settings {
        time_limit: opts.time_limit,
        ..Settings::default()
    };
    solve::complete(&enc.model, &fixed, &settings)
}

fn first_message(d: &Diagnostics) -> String {
    d.iter()
        .next()
        .map_or_else(|| "the encoder failed".to_owned(), |x| x.message.clone())
}

/// The text of the formula written at the span of the encoder's E0405 label.
fn conjunct_text(mission: &Mission, d: &Diagnostic) -> Option<String> {
    let span = d.labels.first()?.span;
    let i = mission
        .formulas
        .nodes()
        .iter()
        .position(|n| n.span == span)?;
    Some(formula_text(
        mission,
        &mission.formulas,
        FormulaId::from_index(i),
    ))
}

fn encode_failure(mission: &Mission, d: &Diagnostics) -> PlanFailure {
    let violated = d.iter().find(|x| x.code == codes::E0405_VIOLATED);
    match violated {
        Some(v) => {
            let conjunct = conjunct_text(mission, v);
            PlanFailure {
                message: match conjunct {
                    Some(c) => format!("{}: `{c}` cannot be met", v.message),
                    None => v.message.clone(),
                },
                status: "violated".to_owned(),
            }
        }
        None => PlanFailure {
            message: first_message(d),
            status: "encode_error".to_owned(),
        },
    }
}

impl sim::Planner for MissionPlanner<'_> {
    fn plan(&mut self, req: &PlanRequest<'_>) -> Result<Plan, PlanFailure> {
        let mission = &self.analysed.mission;
        let history =
            history_of_trace(mission, req.trace).map_err(|d| encode_failure(mission, &d))?;
        let at = EncodeAt {
            step: req.step,
            x0: req.relay_state.clone(),
            history,
            estimates: req.predicted.to_vec(),
        };
        let enc = encode_at(
            self.analysed,
            self.spec,
            &at,
            req.horizon,
            &self.opts.encode,
        )
        .map_err(|d| encode_failure(mission, &d))?;
        let start = match (req.warm_start, self.opts.solver) {
            (Some(shifted), SolverKind::Bnb) if self.opts.warm_start => {
                warm_start(&enc, shifted, &self.opts)
            }
            _ => None,
        };
        let solved = solve_model(&enc.model, &self.opts, start.as_deref());
        let stats = SolveStats {
            status: solved.status.clone(),
            objective: solved.objective,
            nodes: solved.nodes,
            seconds: solved.seconds,
        };
        match (&solved.x, solved.verdict) {
            (Some(x), Verdict::Optimal | Verdict::Feasible) => {
                let mut inputs = extract_inputs(&enc, x);
                inputs.resize(req.horizon, DVector::zeros(req.n_inputs));
                Ok(Plan { inputs, stats })
            }
            _ => Err(PlanFailure {
                message: solved.diagnostic.as_ref().map_or_else(
                    || format!("the solver stopped with status `{}`", solved.status),
                    |d| d.message.clone(),
                ),
                status: solved.status,
            }),
        }
    }
}
