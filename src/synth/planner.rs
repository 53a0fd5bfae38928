//! The receding-horizon planner of the closed loop (MILP-sol of Algorithm 1).
//!
//! Consumes: [`PlanRequest`]s from [`sim::run`] (step ℓ, relay state, trace so far, predicted
//! estimates). Produces: [`Plan`]s — the N relay inputs of the solved progressed spec
//! `[φ]^ℓ₀` with the solve's statistics — or [`PlanFailure`]s naming the solver status and, when
//! the encoder finds one, the conjunct of φ that the history already violates.
//!
//! Warm start: the request's shifted previous plan fixes only the inputs; completing it to a
//! full point would need every literal and epigraph variable, so the solver is started cold
//! (`None`). Each solve is therefore independent of the previous plan, which also keeps runs
//! deterministic.

use nalgebra::DVector;

use super::solver::Verdict;
use super::{
    EncodeAt, SynthOptions, encode_at, extract_inputs, history_of_trace, solve_model,
};
use crate::analysis::Analysed;
use crate::diag::{Diagnostic, Diagnostics, codes};
use crate::ir::{FormulaId, Mission, SpecId};
use crate::semantics::progress::formula_text;
use crate::sim::{self, Plan, PlanFailure, PlanRequest, SolveStats};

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
        let enc = encode_at(&self.analysed, self.spec, &at, req.horizon, &self.opts.encode)
            .map_err(|d| encode_failure(mission, &d))?;
        let solved = solve_model(&enc.model, &self.opts, None);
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
