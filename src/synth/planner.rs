//! The receding-horizon planner of the closed loop (MILP-sol of Algorithm 1).
//!
//! Consumes: [`PlanRequest`]s from [`sim::run`] (step ℓ, relay state, trace so far, predicted
//! estimates). Produces: [`Plan`]s — the N relay inputs of the solved progressed spec
//! `[φ]^ℓ₀` with the solve's statistics — or [`PlanFailure`]s naming the solver status and, when
//! the encoder finds one, the conjunct of φ that the history already violates.
//!
//! Warm start (built-in solver): the previous plan's schedule — its binaries, matched by
//! [`crate::milp::VarOrigin`], which carries every literal's absolute step — is held and
//! [`crate::solve::complete`] re-optimises the inputs and finds the binaries of the steps new
//! to the horizon; when that fails, the request's shifted inputs are held instead. The point
//! seeds the solve's incumbent (the fix-and-propagate dive is then skipped). Holding the
//! schedule rather than the inputs is what survives a service: the reset moves the serviced
//! explorer's predicted estimates, so the old inputs miss the next visit by a little while the
//! same visit times remain feasible. When neither completes, the solve starts cold. All of it
//! is deterministic.

use std::collections::BTreeMap;

use nalgebra::DVector;

use super::solver::{SolverKind, Verdict, solve_model_observed};
use super::{EncodeAt, SynthOptions, encode_at, extract_inputs, history_of_trace};
use crate::analysis::Analysed;
use crate::diag::{Diagnostic, Diagnostics, codes};
use crate::ir::{FormulaId, Mission, SpecId};
use crate::milp::encode::Encoded;
use crate::milp::{VarId, VarKind, VarOrigin};
use crate::sim::{self, Plan, PlanFailure, PlanRequest, SolveStats, SolveStatus, StoppedBy};
use crate::solve::{self, Settings};

/// Plans the relay with the encoder and the chosen solver.
pub struct MissionPlanner<'a> {
    analysed: &'a Analysed,
    spec: SpecId,
    opts: SynthOptions,
    /// The last plan's binaries by origin. The encoder's origins carry absolute steps (atom 10
    /// at ℓ + q = 25), so an origin denotes the same decision in every later model: the
    /// shifted schedule. Origins shared by several binaries of one model are left out.
    schedule: BTreeMap<VarOrigin, f64>,
    /// Receives the built-in solver's progress during each solve (the CLI's live status line).
    observe: Option<solve::Observer<'a>>,
}

impl<'a> MissionPlanner<'a> {
    /// A planner of `spec` in `analysed` with `opts` (its horizon is taken from the requests).
    pub fn new(analysed: &'a Analysed, spec: SpecId, opts: SynthOptions) -> Self {
        Self {
            analysed,
            spec,
            opts,
            schedule: BTreeMap::new(),
            observe: None,
        }
    }

    /// Hands each solve's progress to `observe` as the built-in solver records it (each
    /// improvement of its plan or bound, [`solve::solve_observed`]); the warm start's completion
    /// and HiGHS solves are not observed.
    #[must_use]
    pub fn with_observer(mut self, observe: solve::Observer<'a>) -> Self {
        self.observe = Some(observe);
        self
    }

    /// The warm start of `enc.model` (see the module docs): the previous plan's schedule
    /// completed, else its shifted inputs completed, else `None`.
    fn warm_start(&self, enc: &Encoded, shifted: Option<&[DVector<f64>]>) -> Option<Vec<f64>> {
        let settings = Settings {
            node_limit: self.opts.node_limit,
            time_limit: self.opts.time_limit,
            ..Settings::default()
        };
        let held: Vec<(VarId, f64)> = enc
            .model
            .vars
            .iter()
            .enumerate()
            .filter(|(_, v)| v.kind == VarKind::Binary)
            .filter_map(|(j, v)| {
                let value = *self.schedule.get(&v.origin?)?;
                Some((VarId(u32::try_from(j).ok()?), value))
            })
            .collect();
        if !held.is_empty() {
            if let Some(x) = solve::complete(&enc.model, &held, &settings) {
                return Some(x);
            }
        }
        let inputs: Vec<(VarId, f64)> = enc
            .u
            .iter()
            .zip(shifted?)
            .flat_map(|(vars, u)| vars.iter().copied().zip(u.iter().copied()))
            .collect();
        solve::complete(&enc.model, &inputs, &settings)
    }

    /// Remembers the binaries of a solved plan, by origin.
    fn remember(&mut self, enc: &Encoded, x: &[f64]) {
        let mut schedule: BTreeMap<VarOrigin, Option<f64>> = BTreeMap::new();
        for (v, value) in enc.model.vars.iter().zip(x) {
            if let (VarKind::Binary, Some(origin)) = (v.kind, v.origin) {
                schedule
                    .entry(origin)
                    .and_modify(|seen| *seen = None)
                    .or_insert(Some(value.round()));
            }
        }
        self.schedule = schedule
            .into_iter()
            .filter_map(|(origin, value)| Some((origin, value?)))
            .collect();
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
    Some(crate::ir::print::formula(mission, FormulaId::from_index(i)))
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
                status: SolveStatus::Violated,
                stopped_by: StoppedBy::Proven,
            }
        }
        None => PlanFailure {
            message: first_message(d),
            status: SolveStatus::EncodeError,
            stopped_by: StoppedBy::Other,
        },
    }
}

impl sim::Planner for MissionPlanner<'_> {
    fn decided(&mut self, trace: &sim::Trace) -> Option<bool> {
        let m = &self.analysed.mission;
        let samples = super::samples_of(m, trace).ok()?;
        let times = trace.column("time").unwrap_or_default();
        let specs: Vec<&crate::ir::Spec> = m.specs.get(self.spec.index()).into_iter().collect();
        let report =
            crate::semantics::check::check_samples(m, &samples, Some(&times), &specs).ok()?;
        let r = report.specs.first()?;
        if r.verdict.strong() {
            Some(true)
        } else if !super::recheck(m, &samples, specs.first()?, r)
            .ok()?
            .satisfied
        {
            Some(false)
        } else {
            None
        }
    }

    fn plan(&mut self, req: &PlanRequest<'_>) -> Result<Plan, PlanFailure> {
        let mission = &self.analysed.mission;
        let history =
            history_of_trace(mission, req.trace).map_err(|d| encode_failure(mission, &d))?;
        let history_rho = super::history_robustness_of_trace(mission, req.trace)
            .map_err(|d| encode_failure(mission, &d))?;
        let history_scale = super::history_scale_of_trace(mission, req.trace)
            .map_err(|d| encode_failure(mission, &d))?;
        let at = EncodeAt {
            step: req.step,
            x0: req.relay_state.clone(),
            history,
            history_rho,
            history_scale,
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
        let warm = self.opts.warm_start && self.opts.solver == SolverKind::Bnb;
        let start = warm
            .then(|| self.warm_start(&enc, req.warm_start))
            .flatten();
        let solved = solve_model_observed(&enc.model, &self.opts, start.as_deref(), self.observe);
        let stats = SolveStats {
            status: solved.status,
            stopped_by: solved.stopped_by,
            objective: solved.objective,
            nodes: solved.nodes,
            seconds: solved.seconds,
            presolve_retried: solved.presolve_retried,
        };
        match (&solved.x, solved.verdict) {
            (Some(x), Verdict::Optimal | Verdict::Feasible) => {
                self.remember(&enc, x);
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
                stopped_by: solved.stopped_by,
            }),
        }
    }
}
