//! Algorithm 1: the receding-horizon closed loop of the relay and the explorers.
//!
//! Consumes: a [`SimSetup`] and a [`Planner`]. Produces: a [`SimResult`] (trace, solve log,
//! per-explorer statistics, termination reason), or the setup's validation errors.
//!
//! Each step ℓ, in this order:
//! 1. goal check: explorers with ‖yᵢ − Cx_g‖ ≤ R_f; the termination rule (or the step limit)
//!    may end the run here, after recording row ℓ without re-solving;
//! 2. service: ζᵢ = 1 when ‖(y₀ − ŷᵢ)_axes‖ ≤ η; explorer i is serviced (i ∈ W) when also
//!    the true distance ‖(y₀ − yᵢ)_axes‖ ≤ R (otherwise the attempt is logged as missed);
//! 3. row ℓ is recorded with the pre-reset estimates (the values the MTL atoms see at ℓ);
//! 4. resets: x̂ᵢ = xᵢ for i ∈ W and for explorers inside the goal region;
//! 5. re-solve when ℓ = 0, W ≠ ∅, any reset happened, no plan is left (ℓ ≥ ℓ* + N) or the
//!    previous solve failed. Re-solving on goal resets deviates from the paper (which re-solves
//!    only on services): a goal reset changes the predicted estimates the plan relies on;
//! 6. the input u₀^ℓ of the current plan (zero when none is left) is applied, the relay moves
//!    by x₀^{ℓ+1} = Ā₀x₀^ℓ + B̄₀u₀^ℓ and every explorer by one exact (or RK4) sample.
//!
//! An [`Observer`] sees every step and solve (the CLI draws its progress display from it) and
//! can ask the run to stop at the start of a step: the interrupted run keeps every recorded
//! row and solve, as a run that reached its step limit there.
//!
//! A planner failure is logged; under [`FailurePolicy::Stop`] the run ends at that step, under
//! [`FailurePolicy::KeepPreviousPlan`] the previous plan's remaining inputs are applied, then
//! zero input, and the planner is asked again at the next step.

use nalgebra::DVector;

use super::explorer::Explorer;
use super::observer::{NoObserver, Observer, StepView};
use super::planner::{Plan, PlanFailure, PlanRequest, Planner, SolveStatus, StoppedBy};
use super::result::{ExplorerStats, SimResult, SolveReason, SolveRecord, StopReason};
use super::setup::{FailurePolicy, SimSetup, Termination};
use super::trace::Trace;
use crate::diag::Diagnostic;
use crate::semantics::atoms;

fn axes_distance(a: &DVector<f64>, b: &DVector<f64>, axes: &[usize]) -> f64 {
    axes.iter()
        .map(|&i| (a[i] - b[i]).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// The service test: the relay output `y0` within η of the estimate `yhat` on the service
/// axes, within [`SimSetup::service_tol`] relative to the numbers compared (the scale of the
/// service atom, [`atoms::dist_scale`]).
fn in_service(setup: &SimSetup, y0: &DVector<f64>, yhat: &DVector<f64>) -> bool {
    let d = axes_distance(y0, yhat, &setup.service_axes);
    let scale = atoms::dist_scale(
        setup.service_axes.iter().map(|&k| (y0[k], yhat[k])),
        setup.eta,
    );
    atoms::holds_within(setup.eta - d, scale, setup.service_tol)
}

fn columns(setup: &SimSetup) -> Vec<String> {
    let mut cols = vec!["time".to_owned()];
    cols.extend(
        setup
            .relay
            .output_names
            .iter()
            .map(|o| format!("relay.{o}")),
    );
    cols.extend(
        setup
            .relay
            .input_names
            .iter()
            .map(|u| format!("relay.u.{u}")),
    );
    for e in &setup.explorers {
        cols.extend(e.output_names.iter().map(|o| format!("{}.{o}", e.name)));
        cols.extend(e.output_names.iter().map(|o| format!("{}.est.{o}", e.name)));
        cols.push(format!("{}.e1", e.name));
        cols.push(format!("{}.e2", e.name));
        cols.push(format!("{}.serviced", e.name));
    }
    cols
}

fn check_plan(plan: &Plan, horizon: usize, width: usize) -> Result<(), PlanFailure> {
    if plan.inputs.len() != horizon {
        return Err(PlanFailure {
            message: format!(
                "the plan has `{}` inputs instead of the horizon's `{horizon}`",
                plan.inputs.len()
            ),
            status: SolveStatus::Malformed,
            stopped_by: StoppedBy::Other,
        });
    }
    if plan.inputs.iter().any(|u| u.len() != width) {
        return Err(PlanFailure {
            message: format!("a planned input is not of the relay's width `{width}`"),
            status: SolveStatus::Malformed,
            stopped_by: StoppedBy::Other,
        });
    }
    if plan.inputs.iter().flatten().any(|v| !v.is_finite()) {
        return Err(PlanFailure {
            message: "a planned input is not finite".to_owned(),
            status: SolveStatus::Malformed,
            stopped_by: StoppedBy::Other,
        });
    }
    Ok(())
}

/// Runs Algorithm 1 on a setup with a planner.
pub fn run(setup: &SimSetup, planner: &mut dyn Planner) -> Result<SimResult, Vec<Diagnostic>> {
    run_observed(setup, planner, &mut NoObserver)
}

/// [`run`], reporting every step and solve to `observer` and stopping at the start of the
/// first step at which [`Observer::stop_requested`] is true (the run then ends as at the step
/// limit, with [`StopReason::Interrupted`]).
pub fn run_observed(
    setup: &SimSetup,
    planner: &mut dyn Planner,
    observer: &mut dyn Observer,
) -> Result<SimResult, Vec<Diagnostic>> {
    setup.validate()?;
    let mut explorers = setup
        .explorers
        .iter()
        .enumerate()
        .map(|(i, e)| {
            Explorer::new(
                e,
                &setup.goal,
                setup.ts,
                setup.rk4_substeps,
                setup.unicycle_v_min,
                setup.seed,
                i,
            )
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(|d| vec![d])?;
    let relay = &setup.relay;
    let n_in = relay.b.ncols();
    let q = explorers.len();
    let mut trace = Trace::new(columns(setup));
    let u_col = 1 + relay.c.nrows();
    let mut x0 = relay.x0.clone();
    let mut plan: Vec<DVector<f64>> = Vec::new();
    let mut plan_start = 0usize;
    let mut last_failed = false;
    let mut solves: Vec<SolveRecord> = Vec::new();
    let mut stats: Vec<ExplorerStats> = explorers
        .iter()
        .map(|e| ExplorerStats::new(e.name()))
        .collect();
    let mut n_bar: Option<usize> = None;
    let mut paper_input: Option<DVector<f64>> = None;
    let mut settled = 0u32;
    let mut step = 0usize;
    let stop = loop {
        let inside: Vec<bool> = explorers
            .iter()
            .map(|e| e.goal_distance() <= setup.goal_radius)
            .collect();
        observer.step(&StepView {
            step,
            max_steps: setup.max_steps,
            within_goal: inside.iter().filter(|&&b| b).count(),
            explorers: inside.len(),
            solves: solves.len(),
        });
        let interrupted = observer.stop_requested();
        let all_inside = !inside.is_empty() && inside.iter().all(|&b| b);
        if all_inside && n_bar.is_none() {
            n_bar = Some(step);
        }
        settled = if all_inside { settled + 1 } else { 0 };
        let mut stop = match setup.termination {
            Termination::Paper if all_inside => Some(StopReason::GoalReached { step }),
            Termination::Settled { k } if settled >= k => Some(StopReason::Settled { step, k }),
            _ if interrupted => Some(StopReason::Interrupted { step }),
            _ if step >= setup.max_steps => Some(StopReason::StepLimit { step }),
            _ => None,
        };
        let y0 = &relay.c * &x0;
        let mut serviced = vec![false; q];
        let mut row = vec![step as f64 * setup.ts];
        row.extend(y0.iter());
        row.extend(std::iter::repeat_n(0.0, n_in));
        for (i, e) in explorers.iter().enumerate() {
            let y = e.output();
            let yhat = e.estimated_output();
            if in_service(setup, &y0, &yhat) {
                if axes_distance(&y0, &y, &setup.service_axes) <= setup.comm_radius {
                    serviced[i] = true;
                    stats[i].service_instants.push(step);
                } else {
                    stats[i].missed_services.push(step);
                }
            }
            let e1 = e.e1().norm();
            stats[i].max_e1 = stats[i].max_e1.max(e1);
            row.extend(y.iter());
            row.extend(yhat.iter());
            row.push(e1);
            row.push(e.e2().norm());
            row.push(if serviced[i] { 1.0 } else { 0.0 });
        }
        // A value too large for f64 (e.g. the norm of a huge but finite error) is divergence
        // too: the trace only ever holds numbers its own checker reads back.
        if row.iter().any(|v| !v.is_finite()) {
            break StopReason::Diverged { step };
        }
        trace.push_row(row);
        let open = matches!(stop, None | Some(StopReason::StepLimit { .. }));
        if open && setup.stop_when_decided {
            if let Some(satisfied) = planner.decided(&trace) {
                stop = Some(StopReason::Decided { step, satisfied });
            }
        }
        let mut any_reset = false;
        for (i, e) in explorers.iter_mut().enumerate() {
            if serviced[i] || inside[i] {
                e.reset_estimate();
                any_reset = true;
            }
        }
        let offset = step - plan_start;
        let used_up = offset >= plan.len();
        if n_bar == Some(step) {
            // The paper's effort ends with the input its loop would apply at N̄, where it stops
            // before any re-solve.
            paper_input = Some(
                plan.get(offset)
                    .cloned()
                    .unwrap_or_else(|| DVector::zeros(n_in)),
            );
        }
        if stop.is_none() {
            let reason = if step == 0 {
                Some(SolveReason::Initial)
            } else if serviced.iter().any(|&s| s) {
                Some(SolveReason::Service)
            } else if any_reset {
                Some(SolveReason::GoalReset)
            } else if used_up {
                Some(SolveReason::PlanUsedUp)
            } else if setup.resolve_every.is_some_and(|k| offset >= k) {
                Some(SolveReason::Periodic)
            } else if last_failed {
                Some(SolveReason::Retry)
            } else {
                None
            };
            if let Some(reason) = reason {
                let predicted: Vec<Vec<DVector<f64>>> = explorers
                    .iter()
                    .map(|e| e.predict_outputs(setup.horizon))
                    .collect();
                let warm = (!used_up).then(|| &plan[offset..]);
                let req = PlanRequest {
                    step,
                    ts: setup.ts,
                    horizon: setup.horizon,
                    n_inputs: n_in,
                    relay_state: &x0,
                    trace: &trace,
                    predicted: &predicted,
                    serviced: &serviced,
                    warm_start: warm,
                };
                observer.solve_started(step, reason);
                let outcome = planner
                    .plan(&req)
                    .and_then(|p| check_plan(&p, setup.horizon, n_in).map(|()| p));
                match outcome {
                    Ok(p) => {
                        let mut clamped = 0usize;
                        plan = p
                            .inputs
                            .into_iter()
                            .map(|mut u| {
                                for (v, b) in u.iter_mut().zip(&relay.input_bounds) {
                                    let c = v.clamp(b.lo, b.hi);
                                    if c != *v {
                                        clamped += 1;
                                        *v = c;
                                    }
                                }
                                u
                            })
                            .collect();
                        plan_start = step;
                        last_failed = false;
                        solves.push(SolveRecord::solved(step, reason, p.stats, clamped));
                        observer.solve_finished(&solves[solves.len() - 1]);
                    }
                    Err(f) => {
                        last_failed = true;
                        solves.push(SolveRecord::failed(step, reason, f));
                        observer.solve_finished(&solves[solves.len() - 1]);
                        if setup.on_failure == FailurePolicy::Stop {
                            stop = Some(StopReason::PlannerFailure { step });
                        }
                    }
                }
            }
        }
        let u = plan
            .get(step - plan_start)
            .cloned()
            .unwrap_or_else(|| DVector::zeros(n_in));
        for (j, v) in u.iter().enumerate() {
            trace.set_last(u_col + j, *v);
        }
        if let Some(s) = stop {
            break s;
        }
        x0 = &relay.a * &x0 + &relay.b * &u;
        for e in &mut explorers {
            e.step();
        }
        step += 1;
        let finite = x0.iter().all(|v| v.is_finite()) && explorers.iter().all(Explorer::is_finite);
        if !finite {
            break StopReason::Diverged { step };
        }
    };
    for (s, e) in stats.iter_mut().zip(&explorers) {
        s.final_error = e.error().norm();
        s.final_goal_distance = e.goal_distance();
        s.finish(stop.step());
    }
    Ok(SimResult::new(
        setup,
        trace,
        solves,
        stats,
        (n_bar, paper_input),
        stop,
    ))
}
