//! Synthesis: the stages wired together — encode the progressed spec, solve it, extract and
//! re-check the plan, and plan the relay inside the closed loop.
//!
//! Consumes: an [`Analysed`] mission (the relay's Ā₀, B̄₀ and each explorer's Φ from the
//! analysis), one of its specs and [`SynthOptions`]. Produces: the encoded model at any step ℓ
//! ([`encode_at`]), an open-loop [`PlanReport`] at ℓ = 0 ([`plan_once`]) whose output trajectory
//! is re-checked by the semantics checker, a [`MissionPlanner`] implementing [`sim::Planner`],
//! and the closed-loop verdicts ([`SimulationReport`]).
//!
//! Stages: [`history`] (atom truth values of the recorded trace, the plan's trace), [`solver`]
//! (the built-in branch-and-bound or HiGHS behind one interface), [`planner`] (the receding
//! horizon planner), [`report`] (closed-loop verdicts) and [`html`] (the run's `report.html`).

pub mod explain;
pub mod history;
pub mod html;
pub mod planner;
pub mod report;
pub mod solver;

use std::time::Duration;

use nalgebra::{DMatrix, DVector};

use crate::analysis::Analysed;
use crate::diag::{Diagnostic, Diagnostics, codes};
use crate::ir::{ExplorerId, Mission, ModelId, SpecId};
use crate::milp::Model;
use crate::milp::encode::{self, EncodeInput, EncodeOptions, EncodeStats, Encoded};
use crate::semantics::{SpecReport, check::check_samples};
use crate::sim;

pub use history::{
    history_of_trace, history_robustness, history_robustness_of_trace, history_scale,
    history_scale_of_trace, history_truth, plan_trace, samples_of,
};
pub use html::report_html;
pub use planner::MissionPlanner;
pub use report::{ExplorerVerdict, SimulationReport};
pub use solver::{SolveStatus, Solved, SolverKind, Verdict as SolveVerdict, solve_model};

/// Default relative gap of a solve: the library's own default, so `Settings::default()`, the
/// CLI and the Python bindings stop at the same gap.
pub use crate::solve::DEFAULT_REL_GAP;
/// Default node limit of one solve: the default stopping rule counts work, not seconds, so
/// the same input gives the same plan on any machine. Chosen as what the shipped specs reach
/// in about 20 s of CPU (the earlier default wall-clock limit); `docs/cli.md` has the
/// measurement.
pub const DEFAULT_NODE_LIMIT: u64 = 2_000;
/// Tolerance of the re-checks, relative to the data's scale ([`recheck`]): a plan or run counts
/// as weakly satisfying the spec when it does with every literal allowed to miss by
/// `CHECK_TOL · (1 + s)`, where s is the magnitude of the numbers that literal compares at that
/// sample (|rhs| + Σ |cₖ yₖ| for a row, `semantics::atoms::scale`), the way solvers define a
/// row's feasibility ([`holds_within`](crate::semantics::atoms::holds_within)). The same rule
/// reads the closed loop's history and decides its service test when plans are encoded exactly
/// ([`MarginScope::Complements`](encode::MarginScope::Complements), [`SynthOptions::hold_tol`]).
pub use crate::semantics::atoms::CHECK_TOL;
/// Default number of facets of the polyhedral distance approximation.
pub const DEFAULT_FACETS: u32 = 16;

/// How plans are encoded and solved.
#[derive(Clone, Debug, PartialEq)]
pub struct SynthOptions {
    /// Encoder options (objective, distance encoding, disjunctions).
    pub encode: EncodeOptions,
    /// Which solver.
    pub solver: SolverKind,
    /// Relative gap at which a solve stops.
    pub rel_gap: f64,
    /// Node limit of each solve (the built-in solver's nodes; HiGHS's `mip_max_nodes`).
    pub node_limit: u64,
    /// Wall-clock limit of each solve (opt-in: with it, results depend on the machine).
    pub time_limit: Option<Duration>,
    /// Horizon N; `None` takes the mission's `N` parameter.
    pub horizon: Option<u32>,
    /// Progress lines of the built-in solver on stderr (`Settings::verbosity`).
    pub solver_log: u8,
    /// The built-in solver's neighbourhood search (`Settings::lns`).
    pub lns: bool,
    /// Closed loop: seed each built-in solve with the completed shifted previous plan.
    pub warm_start: bool,
}

impl SynthOptions {
    /// The relative tolerance of the simulator's service test ([`sim::SimSetup::service_tol`]):
    /// [`CHECK_TOL`] when the atoms that must hold are encoded exactly
    /// ([`MarginScope::Complements`](encode::MarginScope::Complements)), as the encoder reads
    /// the history then, else 0.
    pub fn hold_tol(&self) -> f64 {
        match self.encode.margin_scope {
            encode::MarginScope::All => 0.0,
            encode::MarginScope::Complements => CHECK_TOL,
        }
    }
}

impl Default for SynthOptions {
    /// The CLI's defaults: built-in solver, 1-norm objective, polyhedral distance with 16
    /// facets, standard encoding, relative gap [`DEFAULT_REL_GAP`] (1e-2), [`DEFAULT_NODE_LIMIT`] nodes and no time
    /// limit per solve.
    fn default() -> Self {
        Self {
            encode: EncodeOptions {
                distance: encode::DistanceEncoding::Polyhedral(DEFAULT_FACETS),
                margin: encode::PLAN_MARGIN,
                ..EncodeOptions::default()
            },
            solver: SolverKind::Bnb,
            rel_gap: DEFAULT_REL_GAP,
            node_limit: DEFAULT_NODE_LIMIT,
            time_limit: None,
            horizon: None,
            solver_log: 0,
            lns: true,
            warm_start: true,
        }
    }
}

/// An open-loop plan: the relay's inputs, states and outputs over the horizon.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedTrajectory {
    /// Inputs u^q, q = 0..N−1 (q = 0..=N with output feedthrough).
    pub inputs: Vec<DVector<f64>>,
    /// Outputs y^q, q = 0..=N, simulated from x₀ with the inputs through (Ā₀, B̄₀).
    pub outputs: Vec<DVector<f64>>,
    /// The plan as a trace (relay outputs and inputs, explorer predictions).
    pub trace: sim::Trace,
    /// The checker's verdict on the plan's trace (weak satisfaction is what the encoding
    /// promises).
    pub check: SpecReport,
    /// Whether the plan weakly satisfies the spec, up to [`CHECK_TOL`] relative ([`recheck`]).
    pub satisfied: bool,
    /// The plan's weak robustness with every atom's robustness divided by 1 + its scale
    /// ([`Recheck::relative_weak`]).
    pub relative_weak: f64,
}

/// The result of [`plan_once`].
#[derive(Clone, Debug)]
pub struct PlanReport {
    /// The spec planned for.
    pub spec: String,
    /// The horizon N.
    pub horizon: usize,
    /// Sizes of the encoded model.
    pub model: EncodeStats,
    /// The solve.
    pub solve: Solved,
    /// The plan, when the solver found a feasible point.
    pub plan: Option<PlannedTrajectory>,
    /// Why there is no plan (infeasible, limits, numerical trouble), and W0680, for the user.
    pub diagnostics: Diagnostics,
    /// The relay's input names (the columns of the plan's inputs).
    pub input_names: Vec<String>,
}

impl PlanReport {
    /// Human-readable summary.
    pub fn render_text(&self) -> String {
        use std::fmt::Write as _;
        let mut s = String::new();
        let _ = writeln!(s, "spec `{}`, horizon {}", self.spec, self.horizon);
        let _ = writeln!(
            s,
            "model: {} variables ({} binaries), {} rows, {} cones, {} non-zeros",
            self.model.vars,
            self.model.binaries,
            self.model.rows,
            self.model.cones,
            self.model.nonzeros
        );
        s.push_str(&self.solve.render_text());
        if let Some(p) = &self.plan {
            let r = &p.check;
            let _ = writeln!(
                s,
                "plan check: {} (weakly satisfied within {CHECK_TOL:e} relative: {}), robustness [{}, {}]",
                r.verdict.as_str(),
                if p.satisfied { "yes" } else { "no" },
                fmt_num(r.robustness.strong),
                fmt_num(r.robustness.weak)
            );
            let _ = writeln!(s, "inputs [{}]:", self.input_names.join(", "));
            for (q, u) in p.inputs.iter().enumerate() {
                let cells: Vec<String> = u.iter().map(|v| crate::ir::print::num(*v)).collect();
                let _ = writeln!(s, "  {q:>3}: [{}]", cells.join(", "));
            }
        }
        s
    }

    /// The report as a JSON document (deterministic apart from the solve time).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "spec": self.spec,
            "horizon": self.horizon,
            "model": self.model,
            "solve": self.solve.to_json(),
            "plan": self.plan.as_ref().map(|p| serde_json::json!({
                "inputs": p.inputs.iter().map(|u| u.iter().copied().collect::<Vec<f64>>()).collect::<Vec<_>>(),
                "outputs": p.outputs.iter().map(|y| y.iter().copied().collect::<Vec<f64>>()).collect::<Vec<_>>(),
                "check": p.check,
                "satisfied": p.satisfied,
            })),
        })
    }
}

/// A number at 4 decimals, infinities as `+inf`/`-inf` (the synth reports' one format).
pub(crate) fn fmt_num(x: f64) -> String {
    if x.is_finite() {
        crate::ir::print::num(x)
    } else if x > 0.0 {
        "+inf".to_owned()
    } else {
        "-inf".to_owned()
    }
}

/// The relay's (Ā₀, B̄₀), or E0670.
pub fn relay_discrete(analysed: &Analysed) -> Result<(&DMatrix<f64>, &DMatrix<f64>), Diagnostic> {
    analysed.report.relay_discrete().ok_or_else(|| {
        Diagnostic::error(
            codes::E0670_NO_RELAY_MODEL,
            "the analysis computed no discrete relay model",
        )
        .with_help("declare the relay agent and `param Ts` so that the relay can be discretised")
    })
}

/// The closed loop's [`sim::SimSetup`] for `analysed`: the relay's Ā₀, B̄₀, each model's
/// Riccati P, the mission's agents, seed and limits, the horizon of `opts` (else the
/// mission's `N`) and the service axes of `service over [..]` (else the simulator's default,
/// the shared leading outputs), so that "serviced" means what the plan's service atoms mean.
pub fn closed_loop_setup(
    analysed: &Analysed,
    opts: &SynthOptions,
) -> Result<sim::SimSetup, Diagnostics> {
    let m = &analysed.mission;
    let (a_d, b_d) = relay_discrete(analysed)?;
    if let Some(r) = m.relay.as_ref().filter(|r| r.model.has_feedthrough()) {
        return Err(Diagnostic::error(
            codes::E0677_FEEDTHROUGH_LOOP,
            "the closed loop does not simulate output feedthrough (`D`) yet",
        )
        .with_label(r.model.span, "this relay has D ≠ 0")
        .with_help("plan open loop (`mtlc synth` without `--simulate`), or drop `D`")
        .into());
    }
    let mut p = Vec::with_capacity(m.models.len());
    for i in 0..m.models.len() {
        let care = analysed
            .report
            .care(ModelId::from_index(i))
            .ok_or_else(|| {
                Diagnostic::error(
                    codes::E0671_NO_EXPLORER_MODEL,
                    format!("no Riccati solution for model `{}`", m.models[i].name.value),
                )
                .with_help("declare `param k` and a stabilisable explorer model")
            })?;
        p.push(care.p.clone());
    }
    // `-N` stands in for a missing `param N`.
    let with_horizon;
    let m = match opts.horizon {
        Some(n) if m.params.horizon.is_none() => {
            let mut copy = m.clone();
            copy.params.horizon = Some(crate::ir::Spanned::new(n, crate::diag::Span::default()));
            with_horizon = copy;
            &with_horizon
        }
        _ => m,
    };
    let mut setup = sim::setup_from_mission(m, a_d, b_d, &p)
        .map_err(|v| v.into_iter().collect::<Diagnostics>())?;
    if let Some(n) = opts.horizon {
        setup.horizon = n as usize;
    }
    if let Some(axes) = &m.service_axes {
        setup.service_axes = axes.value.clone();
    }
    setup.service_tol = opts.hold_tol();
    setup.solve_limits = sim::SolveLimits {
        node_limit: Some(opts.node_limit),
        time_limit_s: opts.time_limit.map(|t| t.as_secs_f64()),
    };
    Ok(setup)
}

/// The horizon N: the option, else the mission's `N`, else E0402.
pub fn horizon(mission: &Mission, opts: &SynthOptions) -> Result<usize, Diagnostic> {
    opts.horizon
        .or_else(|| mission.params.horizon.as_ref().map(|h| h.value))
        .filter(|&n| n > 0)
        .map(|n| n as usize)
        .ok_or_else(|| {
            Diagnostic::error(codes::E0402_NO_HORIZON, "no planning horizon is given")
                .with_help("set `param N = ...` with N > 0 or pass `-N`")
        })
}

/// Predicted estimated outputs ŷᵢ^q, q = 0..=n, of every explorer from the estimates `x_hat`
/// (one per explorer), propagated by x̂ ← x_g − Φ(x_g − x̂) (no service in between).
pub fn predict_estimates(
    analysed: &Analysed,
    x_hat: &[DVector<f64>],
    n: usize,
) -> Result<Vec<Vec<DVector<f64>>>, Diagnostic> {
    let m = &analysed.mission;
    let mut out = Vec::with_capacity(m.explorers.len());
    for (i, e) in m.explorers.iter().enumerate() {
        let missing = || {
            Diagnostic::error(
                codes::E0671_NO_EXPLORER_MODEL,
                format!(
                    "the analysis has no discrete model of explorer `{}`",
                    e.name.value
                ),
            )
            .with_label(e.span, "explorer declared here")
            .with_help("declare `param Ts`, the goal and an explorer model with a Riccati solution")
        };
        let em = analysed
            .explorer_model(ExplorerId::from_index(i))
            .ok_or_else(missing)?;
        let goal = m.goal.as_ref().map(|g| &g.value).ok_or_else(missing)?;
        let c = &m.model_of(e).c;
        let mut xh = x_hat.get(i).cloned().ok_or_else(missing)?;
        let mut ys = Vec::with_capacity(n + 1);
        ys.push(c * &xh);
        for _ in 0..n {
            xh = em.next_estimate(goal, &xh).ok_or_else(missing)?;
            ys.push(c * &xh);
        }
        out.push(ys);
    }
    Ok(out)
}

/// Everything needed to encode at step ℓ, owned.
#[derive(Clone, Debug)]
pub struct EncodeAt {
    /// The step ℓ.
    pub step: usize,
    /// The relay state x₀^ℓ.
    pub x0: DVector<f64>,
    /// Atom truth values over rows 0..=ℓ.
    pub history: Vec<Vec<bool>>,
    /// Atom robustness over rows 0..=ℓ.
    pub history_rho: Vec<Vec<f64>>,
    /// The magnitude of the numbers each atom compares over rows 0..=ℓ
    /// ([`EncodeInput::history_scale`]).
    pub history_scale: Vec<Vec<f64>>,
    /// Predicted estimates ŷᵢ^{ℓ+q}, q = 0..=N.
    pub estimates: Vec<Vec<DVector<f64>>>,
}

/// The open-loop situation at ℓ = 0: the relay at x₀, the estimates at the explorers' initial
/// states, the history of the single sample y⁰.
pub fn initial_state(analysed: &Analysed, n: usize) -> Result<EncodeAt, Diagnostics> {
    let m = &analysed.mission;
    let relay = m.relay.as_ref().ok_or_else(|| {
        Diagnostics::from(
            Diagnostic::error(codes::E0401_NO_RELAY, "the mission declares no relay agent")
                .with_help("declare the relay whose inputs the plan computes"),
        )
    })?;
    let x_hat: Vec<DVector<f64>> = m.explorers.iter().map(|e| e.x0.clone()).collect();
    let estimates = predict_estimates(analysed, &x_hat, n)?;
    let y0 = &relay.model.c * &relay.x0;
    let first: Vec<DVector<f64>> = estimates.iter().map(|e| e[0].clone()).collect();
    let trace = plan_trace(m, 0.0, &[y0], &[], &[first])?;
    let history = history_of_trace(m, &trace)?;
    let history_rho = history_robustness_of_trace(m, &trace)?;
    let history_scale = history_scale_of_trace(m, &trace)?;
    Ok(EncodeAt {
        step: 0,
        x0: relay.x0.clone(),
        history,
        history_rho,
        history_scale,
        estimates,
    })
}

/// Encodes `spec` at the situation `at` with horizon `n`.
pub fn encode_at(
    analysed: &Analysed,
    spec: SpecId,
    at: &EncodeAt,
    n: usize,
    opts: &EncodeOptions,
) -> Result<Encoded, Diagnostics> {
    let (a_d, b_d) = relay_discrete(analysed)?;
    let input = EncodeInput {
        mission: &analysed.mission,
        spec,
        a_d,
        b_d,
        step: u32::try_from(at.step).unwrap_or(u32::MAX),
        horizon: Some(u32::try_from(n).unwrap_or(u32::MAX)),
        x0: &at.x0,
        history: &at.history,
        history_rho: &at.history_rho,
        history_scale: &at.history_scale,
        estimates: &at.estimates,
    };
    encode::encode(&input, opts)
}

/// The encoded model of `spec` at ℓ = 0 (what `mtlc emit` writes without `--at`).
pub fn encode_initial(
    analysed: &Analysed,
    spec: SpecId,
    opts: &SynthOptions,
) -> Result<Encoded, Diagnostics> {
    let n = horizon(&analysed.mission, opts)?;
    let at = initial_state(analysed, n)?;
    encode_at(analysed, spec, &at, n, &opts.encode)
}

/// The input values of a solution point.
pub fn extract_inputs(enc: &Encoded, x: &[f64]) -> Vec<DVector<f64>> {
    enc.u
        .iter()
        .map(|row| {
            DVector::from_iterator(
                row.len(),
                row.iter().map(|v| x.get(v.index()).copied().unwrap_or(0.0)),
            )
        })
        .collect()
}

/// Relay outputs y^0..y^N from x₀ under `inputs` through (Ā₀, B̄₀), C₀ and D₀: y^q = C x^q +
/// D u^q, with u^q = 0 past the last input (so without feedthrough N inputs give N + 1
/// outputs; with it the plan carries N + 1 inputs, the last one only shaping y^N).
pub fn simulate_relay(
    a_d: &DMatrix<f64>,
    b_d: &DMatrix<f64>,
    model: &crate::ir::LinearModel,
    x0: &DVector<f64>,
    inputs: &[DVector<f64>],
) -> Vec<DVector<f64>> {
    let (c, d) = (&model.c, &model.d);
    let steps = if model.has_feedthrough() {
        inputs.len().saturating_sub(1)
    } else {
        inputs.len()
    };
    let out = |x: &DVector<f64>, q: usize| match inputs.get(q) {
        Some(u) if model.has_feedthrough() => c * x + d * u,
        _ => c * x,
    };
    let mut x = x0.clone();
    let mut ys = Vec::with_capacity(steps + 1);
    ys.push(out(&x, 0));
    for (q, u) in inputs.iter().take(steps).enumerate() {
        x = a_d * &x + b_d * u;
        ys.push(out(&x, q + 1));
    }
    ys
}

/// Plans open loop at ℓ = 0: encode, solve, extract the inputs, simulate the relay's outputs
/// and re-check them (with the explorers' predicted estimates) against the spec.
///
/// An infeasible model, a spec that the bounds already falsify (E0405), limits and solver
/// failures are not errors: the report has no plan and says why in `diagnostics`.
pub fn plan_once(
    analysed: &Analysed,
    spec: SpecId,
    opts: &SynthOptions,
) -> Result<PlanReport, Diagnostics> {
    plan_once_observed(analysed, spec, opts, None)
}

/// [`plan_once`] that hands the built-in solver's progress to `observe` as the incumbent and
/// the bound improve (`mtlc synth`'s live display on a terminal).
pub fn plan_once_observed(
    analysed: &Analysed,
    spec: SpecId,
    opts: &SynthOptions,
    observe: Option<crate::solve::Observer<'_>>,
) -> Result<PlanReport, Diagnostics> {
    let m = &analysed.mission;
    let spec_name = m
        .specs
        .get(spec.index())
        .map(|s| s.name.value.clone())
        .ok_or_else(|| {
            Diagnostics::from(bug(format!("spec index {} out of range", spec.index())))
        })?;
    let n = horizon(m, opts)?;
    let input_names: Vec<String> = m
        .relay
        .as_ref()
        .map(|r| r.model.inputs.iter().map(|u| u.value.clone()).collect())
        .unwrap_or_default();
    let at = initial_state(analysed, n)?;
    let enc = match encode_at(analysed, spec, &at, n, &opts.encode) {
        Ok(e) => e,
        Err(d) if d.iter().all(|x| x.code == codes::E0405_VIOLATED) && !d.is_empty() => {
            return Ok(PlanReport {
                spec: spec_name,
                horizon: n,
                model: EncodeStats::default(),
                solve: Solved::infeasible_by_encoder(),
                plan: None,
                diagnostics: d,
                input_names,
            });
        }
        Err(d) => return Err(d),
    };
    let solved = solver::solve_model_observed(&enc.model, opts, None, observe);
    let mut diagnostics = Diagnostics::new();
    let plan = match &solved.x {
        Some(x) => Some(trajectory(
            analysed,
            spec,
            &enc,
            x,
            &at,
            n,
            &mut diagnostics,
        )?),
        None => {
            let conflict = (solved.verdict == SolveVerdict::Infeasible)
                .then(|| explain::explain(analysed, spec, &at, n, opts))
                .flatten();
            match (conflict, solved.diagnostic.clone()) {
                (Some(c), _) => diagnostics.push(explain::infeasible_diagnostic(
                    m,
                    &spec_name,
                    &c,
                    solved.presolve_retried,
                )),
                (None, Some(d)) => diagnostics.push(d),
                (None, None) => {}
            }
            None
        }
    };
    Ok(PlanReport {
        spec: spec_name,
        horizon: n,
        model: enc.stats.clone(),
        solve: solved,
        plan,
        diagnostics,
        input_names,
    })
}

/// The re-check `mtlc synth` runs on a solver's point, on any point `x` of the model
/// [`encode_initial`] gives (ℓ = 0): its inputs simulated through (Ā₀, B̄₀) and checked against
/// the spec ([`recheck`]). [`plan_once`] runs this on the solver's point; tests run it on
/// constructed plans, so the re-check and E0681 ([`recheck_failure`]) are tested whatever the
/// solver finds. W0680 warnings go into `warnings`.
pub fn recheck_initial(
    analysed: &Analysed,
    spec: SpecId,
    opts: &SynthOptions,
    x: &[f64],
    warnings: &mut Diagnostics,
) -> Result<PlannedTrajectory, Diagnostics> {
    let n = horizon(&analysed.mission, opts)?;
    let at = initial_state(analysed, n)?;
    let enc = encode_at(analysed, spec, &at, n, &opts.encode)?;
    trajectory(analysed, spec, &enc, x, &at, n, warnings)
}

/// E0681: the solver's plan for `spec` fails its re-check ([`PlannedTrajectory::satisfied`] is
/// false). The solver met its rows only to its tolerances, so this is numerical trouble
/// (exit 5, not a bug in mtlc), and what fixes it is the model's scale.
pub fn recheck_failure(m: &Mission, spec: &str, plan: &PlannedTrajectory) -> Diagnostic {
    let d = Diagnostic::error(
        codes::E0681_PLAN_FAILS_RECHECK,
        format!(
            "the solver's plan does not weakly satisfy `{spec}` when re-checked (weak robustness {}, {} relative to the numbers compared; the tolerance is -{CHECK_TOL:e} relative): numerical trouble in a badly scaled model",
            crate::ir::print::short(plan.check.robustness.weak),
            crate::ir::print::short(plan.relative_weak),
        ),
    )
    .with_help("the solver meets rows only to a tolerance relative to the model's largest numbers: tighten the relay's input and state `bounds`, change units so that outputs, regions and the entries of B and C have similar magnitudes, or raise `--margin`");
    match m.spec(spec) {
        Some(s) => d.with_label(s.name.span, "planned for this spec"),
        None => d,
    }
}

/// The plan of the solution `x`, re-checked; W0680 for each obligation it meets only past the
/// horizon goes into `warnings`.
fn trajectory(
    analysed: &Analysed,
    spec: SpecId,
    enc: &Encoded,
    x: &[f64],
    at: &EncodeAt,
    n: usize,
    warnings: &mut Diagnostics,
) -> Result<PlannedTrajectory, Diagnostics> {
    let m = &analysed.mission;
    let (a_d, b_d) = relay_discrete(analysed)?;
    let relay = m
        .relay
        .as_ref()
        .ok_or_else(|| Diagnostics::from(bug("the relay vanished after encoding".into())))?;
    let inputs = extract_inputs(enc, x);
    let outputs = simulate_relay(a_d, b_d, &relay.model, &at.x0, &inputs);
    let ts = m.params.ts.as_ref().map_or(1.0, |t| t.value);
    let est: Vec<Vec<DVector<f64>>> = (0..=n)
        .map(|q| {
            at.estimates
                .iter()
                .map(|e| e.get(q).cloned().unwrap_or_else(|| DVector::zeros(0)))
                .collect()
        })
        .collect();
    let trace = plan_trace(m, ts, &outputs, &inputs, &est)?;
    let samples = samples_of(m, &trace)?;
    let times = trace.column("time").unwrap_or_default();
    let specs: Vec<&crate::ir::Spec> = m.specs.get(spec.index()).into_iter().collect();
    let report = check_samples(m, &samples, Some(&times), &specs)?;
    let check = report
        .specs
        .into_iter()
        .next()
        .ok_or_else(|| Diagnostics::from(bug("the checker returned no verdict".into())))?;
    let spec_ir = specs
        .first()
        .ok_or_else(|| Diagnostics::from(bug("the planned spec vanished".into())))?;
    let re = recheck(m, &samples, spec_ir, &check)?;
    if let Some(s) = specs.first() {
        let found = crate::semantics::deferred(&m.formulas, &m.regions, &samples, s.root)?;
        for d in found {
            warnings.push(deferred_warning(m, &d, n));
        }
    }
    Ok(PlannedTrajectory {
        inputs,
        outputs,
        trace,
        check,
        satisfied: re.satisfied,
        relative_weak: re.relative_weak,
    })
}

/// W0680 for the obligation `d` of a plan over steps 0..=`n`: the sub-formula, its window, the
/// horizon that decides it (its step + window end + L of its operands), or for an unbounded
/// window that none does.
pub fn deferred_warning(m: &Mission, d: &crate::semantics::Deferred, n: usize) -> Diagnostic {
    use crate::analysis::horizon::{Horizon, necessary_length};
    use crate::ir::FormulaKind;
    let text = crate::ir::print::formula(m, d.node);
    let shown = if d.negated {
        format!("!({text})")
    } else {
        text
    };
    let node = m.formulas.node(d.node);
    let operands = m
        .formulas
        .children(d.node)
        .map(|c| necessary_length(&m.formulas, c))
        .fold(Horizon::Finite(0), Horizon::max);
    let kind = match &node.kind {
        FormulaKind::Until { .. } => "`U`",
        FormulaKind::Always { .. } => "`!G`",
        _ => "`F`",
    };
    let window = match d.window {
        (lo, Some(hi)) => format!("[{lo}, {hi}]"),
        (lo, None) => format!("[{lo}, ∞)"),
    };
    let label = format!(
        "evaluated at step {}: its window is {window}, the plan ends at step {n}",
        d.step
    );
    let help = match (d.window.1, operands) {
        (Some(hi), Horizon::Finite(l)) => {
            let needs = hi.saturating_add(l);
            let met = if d.window.0 > n as u64 {
                "its window opens after the plan ends, so no plan has to meet it"
            } else {
                "the plan does not meet it within the horizon and need not"
            };
            let max = u64::from(crate::limits::MAX_HORIZON);
            if needs > max {
                format!(
                    "{met} (doing nothing satisfies it weakly); only a horizon N >= {needs} decides it, beyond the largest one, {max}: shorten the window"
                )
            } else {
                format!(
                    "{met} (doing nothing satisfies it weakly); a horizon N >= {needs} decides it (`-N {needs}` or `param N = {needs};`)"
                )
            }
        }
        _ => format!(
            "an unbounded {kind} never has to be met within a horizon, so the plan may postpone it forever; bound its window (e.g. `F[0, {n}]`) to make the plan meet it"
        ),
    };
    Diagnostic::warning(
        codes::W0680_DEFERRED,
        format!("`{shown}` holds only because its window reaches past the horizon"),
    )
    .with_label(node.span, label)
    .with_help(help)
}

/// The re-check of a plan or a run against its spec, within [`CHECK_TOL`] relative.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Recheck {
    /// Weakly satisfied, or within the tolerance.
    pub satisfied: bool,
    /// The weak robustness with every atom's robustness ρ replaced by ρ / (1 + s), s the
    /// magnitude of the numbers it compares (`semantics::Evaluator::relative`); the spec holds
    /// with each literal relaxed by τ · (1 + s) exactly when this is at least −τ.
    pub relative_weak: f64,
}

/// Re-checks `samples` against `spec`, whose checker report is `r`: satisfied when `r` is
/// weakly satisfied, its weak robustness is at least −[`CHECK_TOL`] (the absolute floor), or
/// its robustness relative to the data's scale is at least −[`CHECK_TOL`].
pub fn recheck(
    m: &Mission,
    samples: &crate::semantics::Samples,
    spec: &crate::ir::Spec,
    r: &SpecReport,
) -> Result<Recheck, Diagnostic> {
    let relative_weak = crate::semantics::eval::Evaluator::new(&m.formulas, &m.regions, samples)
        .relative()
        .robustness(spec.root)?
        .weak;
    // The relative robustness is already ρ / (1 + s): its rule has scale 0.
    let within = |rho: f64| crate::semantics::atoms::holds_within(rho, 0.0, CHECK_TOL);
    let satisfied = r.verdict.weak() || within(r.robustness.weak) || within(relative_weak);
    Ok(Recheck {
        satisfied,
        relative_weak,
    })
}

/// An internal-invariant failure of the synthesis stages.
pub(crate) fn bug(what: String) -> Diagnostic {
    Diagnostic::error(codes::E0000_BUG, format!("synthesis: {what}"))
        .with_help("this is a bug in mtlc; please report it with the mission")
}

/// One line of model sizes: variables, binaries, rows, cones, non-zeros.
pub fn model_summary(model: &Model) -> String {
    let s = model.summary();
    format!(
        "{} variables ({} binaries), {} rows, {} cones, {} non-zeros",
        s.variables, s.binaries, s.rows, s.cones, s.nonzeros
    )
}

/// The situation at step ℓ = `step` from a recorded trace (`mtlc emit --at L --trace FILE`):
/// the history is the trace's rows 0..=ℓ; the relay state is simulated from x₀ with the
/// trace's `relay.u.*` inputs of rows 0..ℓ−1; the explorers' estimates are dead-reckoned from
/// their initial states (a CSV carries estimated outputs, not estimated states, so services in
/// the history are not replayed).
pub fn situation_at(
    analysed: &Analysed,
    trace: &crate::semantics::Trace,
    step: usize,
    n: usize,
) -> Result<EncodeAt, Diagnostics> {
    let m = &analysed.mission;
    let samples = trace.samples(m)?;
    if samples.len() <= step {
        return Err(Diagnostic::error(
            codes::E0676_BAD_HISTORY,
            format!(
                "the history has {} samples, step `{step}` needs {}",
                samples.len(),
                step + 1
            ),
        )
        .with_help("record the trace up to the step or lower `--at`")
        .into());
    }
    let history = history_truth(m, &samples.prefix(step + 1))?;
    let history_rho = history_robustness(m, &samples.prefix(step + 1))?;
    let history_scale = history_scale(m, &samples.prefix(step + 1))?;
    let relay = m.relay.as_ref().ok_or_else(|| {
        Diagnostics::from(
            Diagnostic::error(codes::E0401_NO_RELAY, "the mission declares no relay agent")
                .with_help("declare the relay whose inputs the plan computes"),
        )
    })?;
    let (a_d, b_d) = relay_discrete(analysed)?;
    let mut columns = Vec::with_capacity(relay.model.n_inputs());
    for u in &relay.model.inputs {
        let name = format!("relay.u.{}", u.value);
        let values = if step == 0 {
            Vec::new()
        } else {
            trace.values(&name).map_err(|_| {
                Diagnostic::error(
                    codes::E0676_BAD_HISTORY,
                    format!("the history has no input column `{name}`"),
                )
                .with_help("the relay state at the step is replayed from the recorded inputs; add the `relay.u.*` columns")
            })?
        };
        columns.push(values);
    }
    let inputs: Vec<DVector<f64>> = (0..step)
        .map(|j| {
            DVector::from_iterator(
                columns.len(),
                columns.iter().map(|c| c.get(j).copied().unwrap_or(0.0)),
            )
        })
        .collect();
    let mut x0 = relay.x0.clone();
    for u in &inputs {
        x0 = a_d * &x0 + b_d * u;
    }
    let x_hat: Vec<DVector<f64>> = m.explorers.iter().map(|e| e.x0.clone()).collect();
    let all = predict_estimates(analysed, &x_hat, step + n)?;
    let estimates = all
        .into_iter()
        .map(|e| e.into_iter().skip(step).collect())
        .collect();
    Ok(EncodeAt {
        step,
        x0,
        history,
        history_rho,
        history_scale,
        estimates,
    })
}
