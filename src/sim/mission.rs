//! Building a [`SimSetup`] from a lowered mission and the analysis' numbers.
//!
//! Consumes: an [`ir::Mission`], the relay's discretisation (Ā₀, B̄₀) and one Riccati solution P
//! per explorer model (indexed like [`ir::Mission::models`]). Produces: a validated
//! [`SimSetup`] with the defaults below, or every missing or inconsistent item as diagnostics
//! labelled with the mission's spans; and the regions as [`PlotRegion`]s on the plan axes.
//!
//! Defaults: the plan axes are the leading outputs whose names agree between the relay and every
//! explorer model (e.g. `x`, `y`); the service axes are the ones the expanded `service` atoms
//! compare (the mission's `service over [..]`, see `analysis::service`), so the simulator
//! services exactly when the spec's atom holds; the termination rule is [`Termination::Paper`], the failure policy
//! [`FailurePolicy::Stop`], the seed 0 and the step limit 1000 when the mission sets none.

use nalgebra::DMatrix;

use super::setup::{
    DEFAULT_RK4_SUBSTEPS, DEFAULT_V_MIN, ExplorerSetup, FailurePolicy, RelaySetup, SimSetup,
    SolveLimits, Termination,
};
use super::svg::{PlotRegion, PlotShape};
use crate::diag::{Diagnostic, codes};
use crate::ir::{Mission, RegionKind, Spanned};

/// Step limit used when the mission sets none.
pub const DEFAULT_MAX_STEPS: usize = 1000;

/// E0650 for a parameter (or the goal) the closed loop needs: `name` is spelled as in the
/// language (`Ts`, `N`, `Rf`, `goal`).
fn missing(name: &str) -> Diagnostic {
    let (what, help) = if name == "goal" {
        (
            "the simulation needs the explorers' goal state `goal`".to_string(),
            "declare it with `goal = [..];`, one entry per state of the explorer models"
                .to_string(),
        )
    } else {
        let or_flag = if name == "N" { " or pass `-N`" } else { "" };
        (
            format!("the simulation needs the parameter `{name}`"),
            format!(
                "declare it with `param {name} = ...;`{or_flag} (see docs/language.md, \"Parameters\")"
            ),
        )
    };
    Diagnostic::error(codes::E0650_SIM_INVALID_PARAMETER, what).with_help(help)
}

fn required<T: Copy>(p: Option<&Spanned<T>>, name: &str, errs: &mut Vec<Diagnostic>) -> Option<T> {
    let v = p.map(|s| s.value);
    if v.is_none() {
        errs.push(missing(name));
    }
    v
}

fn names(v: &[Spanned<String>]) -> Vec<String> {
    v.iter().map(|s| s.value.clone()).collect()
}

/// The axes of the service distance: exactly those the expanded `service` atoms compare
/// ([`crate::analysis::service::service_axes`]: the mission's `service over [..]`, else the
/// explorers' non-zero output rows), restricted to the shared axes; the shared axes when the
/// mission has no explorer.
fn service_axes(m: &Mission, shared: &[usize]) -> Vec<usize> {
    if m.explorers.is_empty() {
        return shared.to_vec();
    }
    let axes = crate::analysis::service::service_axes(m, crate::ir::ExplorerId(0));
    let kept: Vec<usize> = axes.into_iter().filter(|a| shared.contains(a)).collect();
    if kept.is_empty() {
        shared.to_vec()
    } else {
        kept
    }
}

/// The common leading output axes of the relay and every explorer model.
fn shared_axes(m: &Mission, relay_outputs: &[String]) -> Vec<usize> {
    (0..relay_outputs.len())
        .take_while(|&i| {
            m.explorers.iter().all(|e| {
                m.models
                    .get(e.model.index())
                    .and_then(|model| model.outputs.get(i))
                    .is_some_and(|o| o.value == relay_outputs[i])
            })
        })
        .collect()
}

/// Builds the setup of `mission` with the relay's discrete (Ā₀, B̄₀) and the Riccati solutions
/// `p[model]`.
pub fn setup_from_mission(
    mission: &Mission,
    relay_a_bar: &DMatrix<f64>,
    relay_b_bar: &DMatrix<f64>,
    p: &[DMatrix<f64>],
) -> Result<SimSetup, Vec<Diagnostic>> {
    let mut errs = Vec::new();
    let pr = &mission.params;
    let ts = required(pr.ts.as_ref(), "Ts", &mut errs);
    let horizon = required(pr.horizon.as_ref(), "N", &mut errs);
    // A mission without explorers is a single-agent receding-horizon loop: the explorer
    // parameters are not needed there (R = R_f = 1, η = 0 stand in, unused).
    let alone = mission.explorers.is_empty();
    let explorer_param = |p: Option<&Spanned<f64>>, name: &str, errs: &mut Vec<Diagnostic>| {
        if alone {
            Some(p.map_or(if name == "eta" { 0.0 } else { 1.0 }, |s| s.value))
        } else {
            required(p, name, errs)
        }
    };
    let comm_radius = explorer_param(pr.comm_radius.as_ref(), "R", &mut errs);
    let goal_radius = explorer_param(pr.goal_radius.as_ref(), "Rf", &mut errs);
    let eta = explorer_param(pr.eta.as_ref(), "eta", &mut errs);
    let Some(relay) = &mission.relay else {
        errs.push(
            Diagnostic::error(
                codes::E0651_SIM_SHAPE_MISMATCH,
                "the simulation needs a relay agent",
            )
            .with_help("declare the relay agent and its dynamics"),
        );
        return Err(errs);
    };
    let goal = match &mission.goal {
        Some(g) => g.value.clone(),
        None if alone => nalgebra::DVector::zeros(0),
        None => {
            errs.push(missing("goal"));
            return Err(errs);
        }
    };
    let relay_outputs = names(&relay.model.outputs);
    let axes = shared_axes(mission, &relay_outputs);
    if axes.len() < 2 {
        errs.push(
            Diagnostic::error(
                codes::E0651_SIM_SHAPE_MISMATCH,
                "the relay and the explorers share fewer than two leading output names",
            )
            .with_label(relay.model.span, "relay outputs declared here")
            .with_help("name the planar position outputs alike (e.g. `x, y`) and list them first"),
        );
    }
    let mut explorers = Vec::with_capacity(mission.explorers.len());
    for e in &mission.explorers {
        let Some(model) = mission.models.get(e.model.index()) else {
            errs.push(
                Diagnostic::error(
                    codes::E0000_BUG,
                    format!("explorer `{}` refers to a missing model", e.name.value),
                )
                .with_label(e.span, "explorer declared here")
                .with_help("this is a bug in mtlc, please report it"),
            );
            continue;
        };
        let Some(pm) = p.get(e.model.index()) else {
            errs.push(
                Diagnostic::error(
                    codes::E0651_SIM_SHAPE_MISMATCH,
                    format!("no Riccati solution for the model of `{}`", e.name.value),
                )
                .with_label(e.span, "explorer declared here")
                .with_help("this is a bug in mtlc: the analysis computes one P per model"),
            );
            continue;
        };
        explorers.push(ExplorerSetup {
            name: e.name.value.clone(),
            a: model.a.clone(),
            b: model.b.clone(),
            c: model.c.clone(),
            p: pm.clone(),
            x0: e.x0.clone(),
            dbar: e.dbar.value,
            plant: e.plant,
            output_names: names(&model.outputs),
        });
    }
    let (Some(ts), Some(horizon), Some(comm_radius), Some(goal_radius), Some(eta)) =
        (ts, horizon, comm_radius, goal_radius, eta)
    else {
        return Err(errs);
    };
    if !errs.is_empty() {
        return Err(errs);
    }
    let setup = SimSetup {
        ts,
        horizon: horizon as usize,
        relay: RelaySetup {
            a: relay_a_bar.clone(),
            b: relay_b_bar.clone(),
            c: relay.model.c.clone(),
            x0: relay.x0.clone(),
            input_bounds: relay.input_bounds.clone(),
            output_names: relay_outputs,
            input_names: names(&relay.model.inputs),
        },
        explorers,
        goal,
        eta,
        service_axes: service_axes(mission, &axes),
        service_tol: 0.0,
        plane_axes: [axes[0], axes[1]],
        comm_radius,
        goal_radius,
        v_t: pr.v_t.as_ref().map(|v| v.value),
        seed: pr.seed.as_ref().map_or(0, |s| s.value),
        max_steps: pr.max_steps.as_ref().map_or(
            if alone {
                2 * horizon as usize
            } else {
                DEFAULT_MAX_STEPS
            },
            |s| s.value as usize,
        ),
        termination: Termination::Paper,
        on_failure: FailurePolicy::Stop,
        rk4_substeps: DEFAULT_RK4_SUBSTEPS,
        unicycle_v_min: DEFAULT_V_MIN,
        resolve_every: alone.then_some(1),
        stop_when_decided: alone,
        solve_limits: SolveLimits::default(),
    };
    setup.validate()?;
    Ok(setup)
}

/// The mission's boxes and balls projected on the plan axes (polytopes are not drawn).
pub fn plot_regions(mission: &Mission, plane_axes: [usize; 2]) -> Vec<PlotRegion> {
    let [ax, ay] = plane_axes;
    mission
        .regions
        .iter()
        .filter_map(|r| {
            let shape = match &r.kind {
                RegionKind::Box { lo, hi } => PlotShape::Rect {
                    lo: [*lo.get(ax)?, *lo.get(ay)?],
                    hi: [*hi.get(ax)?, *hi.get(ay)?],
                },
                RegionKind::Ball { center, radius } => PlotShape::Circle {
                    center: [*center.get(ax)?, *center.get(ay)?],
                    radius: *radius,
                },
                RegionKind::Polytope { .. } => return None,
            };
            Some(PlotRegion {
                name: r.name.value.clone(),
                shape,
            })
        })
        .collect()
}
