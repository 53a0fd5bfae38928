//! The numbers a closed-loop run needs, and their validation.
//!
//! Consumes: matrices and parameters (built by the integrator from an analysed mission, or by
//! hand in tests). Produces: a [`SimSetup`] that [`SimSetup::validate`] has checked for shapes
//! and ranges, so the stepping code can index without failing.

use nalgebra::{DMatrix, DVector};

use crate::diag::{Diagnostic, codes};
use crate::ir::{Plant, Range};

/// The relay agent in discrete time: x₀^{ℓ+1} = Ā₀x₀^ℓ + B̄₀u₀^ℓ, y₀ = C₀x₀.
#[derive(Clone, Debug, PartialEq)]
pub struct RelaySetup {
    /// Ā₀, l × l.
    pub a: DMatrix<f64>,
    /// B̄₀, l × n.
    pub b: DMatrix<f64>,
    /// C₀, z × l.
    pub c: DMatrix<f64>,
    /// Initial state x₀(0).
    pub x0: DVector<f64>,
    /// Bounds of each input component; planned inputs are clamped to them.
    pub input_bounds: Vec<Range>,
    /// Output names (trace columns `relay.<out>`).
    pub output_names: Vec<String>,
    /// Input names (trace columns `relay.u.<input>`).
    pub input_names: Vec<String>,
}

/// One explorer in continuous time: ẋ = Ax + Bu + d, y = Cx, u = Ke₂, K = BᵀP.
#[derive(Clone, Debug, PartialEq)]
pub struct ExplorerSetup {
    /// Name (trace column prefix).
    pub name: String,
    /// A, m × m.
    pub a: DMatrix<f64>,
    /// B, m × n.
    pub b: DMatrix<f64>,
    /// C, z × m.
    pub c: DMatrix<f64>,
    /// The Riccati solution P, m × m.
    pub p: DMatrix<f64>,
    /// Initial state xᵢ(0) (for the unicycle: the flat state (x, y, ẋ, ẏ)).
    pub x0: DVector<f64>,
    /// Disturbance bound d̄ᵢ: each component is uniform in [−d̄ᵢ/2, d̄ᵢ/2].
    pub dbar: f64,
    /// The simulated plant.
    pub plant: Plant,
    /// Output names (trace columns `<name>.<out>` and `<name>.est.<out>`).
    pub output_names: Vec<String>,
}

impl ExplorerSetup {
    /// The feedback gain K = BᵀP.
    pub fn gain(&self) -> DMatrix<f64> {
        self.b.transpose() * &self.p
    }

    /// The closed-loop matrix A_cl = A − BBᵀP of the estimated tracking error.
    pub fn closed_loop(&self) -> DMatrix<f64> {
        &self.a - &self.b * self.gain()
    }
}

/// When the closed loop stops (besides the step limit).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Termination {
    /// Algorithm 1's loop condition: stop at the first step where every explorer is within R_f.
    Paper,
    /// Stop once every explorer has been within R_f for `k` consecutive steps.
    Settled {
        /// Consecutive steps required (≥ 1).
        k: u32,
    },
}

/// What to do when the planner fails.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FailurePolicy {
    /// Stop the run at the failing step.
    Stop,
    /// Keep applying the previous plan while it has inputs left, then zero input.
    KeepPreviousPlan,
}

/// The limits each solve of a run is given, as the planner applies them; recorded in
/// `summary.json` and `summary.txt` so a run says what bound its solves.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct SolveLimits {
    /// Branch-and-bound nodes per solve (`None`: none).
    pub node_limit: Option<u64>,
    /// Wall-clock seconds per solve (`None`: none).
    pub time_limit_s: Option<f64>,
}

impl std::fmt::Display for SolveLimits {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match (self.node_limit, self.time_limit_s) {
            (None, None) => f.write_str("none"),
            (Some(n), None) => write!(f, "{n} nodes"),
            (None, Some(t)) => write!(f, "{t} s"),
            (Some(n), Some(t)) => write!(f, "{n} nodes or {t} s"),
        }
    }
}

/// Everything a closed-loop run needs.
#[derive(Clone, Debug, PartialEq)]
pub struct SimSetup {
    /// Sampling period T_s in seconds (> 0).
    pub ts: f64,
    /// Receding horizon N in steps (> 0): plans have N inputs; predictions cover q = 0..=N.
    pub horizon: usize,
    /// The relay agent.
    pub relay: RelaySetup,
    /// The explorers.
    pub explorers: Vec<ExplorerSetup>,
    /// The common goal state x_g.
    pub goal: DVector<f64>,
    /// Service distance η (≥ 0) between the relay and an explorer's estimated output.
    pub eta: f64,
    /// Output indices (valid for the relay and every explorer) the service distance uses.
    pub service_axes: Vec<usize>,
    /// Relative tolerance of the service test: a step services explorer i when the distance d
    /// to its estimate holds η − d within `service_tol` relative to the numbers compared
    /// ([`crate::semantics::atoms::holds_within`], the rule of the re-checks; 0 is the exact
    /// test d ≤ η, used but for plans encoded exactly, [`crate::synth::CHECK_TOL`]).
    pub service_tol: f64,
    /// Output indices of the plan view (x, y) in the figures.
    pub plane_axes: [usize; 2],
    /// Communication radius R (> 0): a service needs the true distance to be at most R.
    pub comm_radius: f64,
    /// Goal radius R_f (> 0).
    pub goal_radius: f64,
    /// Maximum tolerable estimation error V_T, drawn in the ‖e₁‖ figure when given.
    pub v_t: Option<f64>,
    /// Seed of the disturbance streams.
    pub seed: u64,
    /// The run stops after this many steps at most.
    pub max_steps: usize,
    /// The termination rule.
    pub termination: Termination,
    /// The planner-failure policy.
    pub on_failure: FailurePolicy,
    /// RK4 substeps per sample for nonlinear plants (≥ 1).
    pub rk4_substeps: usize,
    /// Speed floor v_min of the unicycle's feedback linearisation (> 0).
    pub unicycle_v_min: f64,
    /// Re-solve at least every this many steps (≥ 1); `None`: only when Algorithm 1 does.
    pub resolve_every: Option<usize>,
    /// Ask the planner after every step whether the realised trace already decides the spec
    /// ([`super::Planner::decided`]) and stop when it does (single-agent missions).
    pub stop_when_decided: bool,
    /// The limits of each solve (recorded only: the planner applies its own).
    pub solve_limits: SolveLimits,
}

/// Number of RK4 substeps per sample used when none is chosen.
pub const DEFAULT_RK4_SUBSTEPS: usize = 50;

/// Speed floor of the unicycle's feedback linearisation used when none is chosen.
pub const DEFAULT_V_MIN: f64 = 1e-2;

fn invalid(what: impl Into<String>, help: &str) -> Diagnostic {
    Diagnostic::error(codes::E0650_SIM_INVALID_PARAMETER, what).with_help(help)
}

fn shape(what: impl Into<String>) -> Diagnostic {
    Diagnostic::error(codes::E0651_SIM_SHAPE_MISMATCH, what)
        .with_help("check the dimensions of the models, the goal and the initial states")
}

fn all_finite_m(m: &DMatrix<f64>) -> bool {
    m.iter().all(|v| v.is_finite())
}

fn all_finite_v(v: &DVector<f64>) -> bool {
    v.iter().all(|x| x.is_finite())
}

impl SimSetup {
    /// Checks shapes and ranges; every error found is returned, in a fixed order.
    pub fn validate(&self) -> Result<(), Vec<Diagnostic>> {
        let mut errs = Vec::new();
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !positive(self.ts) {
            errs.push(invalid(
                format!("sampling period `{}` is not positive", self.ts),
                "set `ts` to a positive number of seconds",
            ));
        }
        if self.horizon == 0 {
            errs.push(invalid(
                "horizon `0` is not positive",
                "set the horizon to at least one step",
            ));
        }
        if !(self.eta.is_finite() && self.eta >= 0.0) {
            errs.push(invalid(
                format!("service distance `{}` is negative or not finite", self.eta),
                "set `eta` to a number in [0, R)",
            ));
        }
        if !positive(self.comm_radius) {
            errs.push(invalid(
                format!(
                    "communication radius `{}` is not positive",
                    self.comm_radius
                ),
                "set `R` to a positive number",
            ));
        }
        if !positive(self.goal_radius) {
            errs.push(invalid(
                format!("goal radius `{}` is not positive", self.goal_radius),
                "set `R_f` to a positive number",
            ));
        }
        if matches!(self.termination, Termination::Settled { k: 0 }) {
            errs.push(invalid(
                "settling count `0` is not positive",
                "ask for at least one step inside the goal region",
            ));
        }
        if self.rk4_substeps == 0 {
            errs.push(invalid(
                "RK4 substep count `0` is not positive",
                "use at least one substep per sample",
            ));
        }
        if !positive(self.unicycle_v_min) {
            errs.push(invalid(
                format!("speed floor `{}` is not positive", self.unicycle_v_min),
                "set the unicycle speed floor to a small positive number",
            ));
        }
        if self.explorers.is_empty() && !self.stop_when_decided {
            errs.push(invalid(
                "the mission has no explorer to simulate",
                "declare at least one explorer, or stop the run when the spec is decided",
            ));
        }
        if self.resolve_every == Some(0) {
            errs.push(invalid(
                "re-solve period `0` is not positive",
                "re-solve at least every step (`1`)",
            ));
        }
        self.validate_relay(&mut errs);
        for e in &self.explorers {
            self.validate_explorer(e, &mut errs);
        }
        if errs.is_empty() { Ok(()) } else { Err(errs) }
    }

    fn validate_relay(&self, errs: &mut Vec<Diagnostic>) {
        let r = &self.relay;
        let l = r.a.nrows();
        if r.a.ncols() != l || r.b.nrows() != l || r.c.ncols() != l || r.x0.len() != l {
            errs.push(shape(format!(
                "relay matrices do not agree on `{l}` states"
            )));
            return;
        }
        if r.input_bounds.len() != r.b.ncols() || r.input_names.len() != r.b.ncols() {
            errs.push(shape(format!(
                "relay has `{}` inputs but `{}` bounds and `{}` input names",
                r.b.ncols(),
                r.input_bounds.len(),
                r.input_names.len()
            )));
        }
        if let Some(k) = r
            .input_bounds
            .iter()
            .position(|b| b.lo.is_nan() || b.hi.is_nan() || b.lo > b.hi)
        {
            let name = r.input_names.get(k).map_or("?", String::as_str);
            errs.push(invalid(
                format!("the bounds of relay input `{name}` are empty or not numbers"),
                "give each input bound as `[lo, hi]` with lo ≤ hi",
            ));
        }
        if r.output_names.len() != r.c.nrows() {
            errs.push(shape(format!(
                "relay has `{}` outputs but `{}` output names",
                r.c.nrows(),
                r.output_names.len()
            )));
        }
        if !(all_finite_m(&r.a) && all_finite_m(&r.b) && all_finite_m(&r.c) && all_finite_v(&r.x0))
        {
            errs.push(invalid(
                "relay model or initial state has a non-finite entry",
                "every matrix entry must be a finite number",
            ));
        }
        let z = r.c.nrows();
        for &ax in self.service_axes.iter().chain(self.plane_axes.iter()) {
            if ax >= z {
                errs.push(shape(format!(
                    "output axis `{ax}` is out of range for the relay's `{z}` outputs"
                )));
            }
        }
    }

    fn validate_explorer(&self, e: &ExplorerSetup, errs: &mut Vec<Diagnostic>) {
        let m = e.a.nrows();
        let ok = e.a.ncols() == m
            && e.b.nrows() == m
            && e.c.ncols() == m
            && e.p.nrows() == m
            && e.p.ncols() == m
            && e.x0.len() == m
            && self.goal.len() == m;
        if !ok {
            errs.push(shape(format!(
                "explorer `{}` has matrices, P, goal or initial state not of `{m}` states",
                e.name
            )));
            return;
        }
        if e.output_names.len() != e.c.nrows() {
            errs.push(shape(format!(
                "explorer `{}` has `{}` outputs but `{}` output names",
                e.name,
                e.c.nrows(),
                e.output_names.len()
            )));
        }
        let finite = all_finite_m(&e.a)
            && all_finite_m(&e.b)
            && all_finite_m(&e.c)
            && all_finite_m(&e.p)
            && all_finite_v(&e.x0)
            && all_finite_v(&self.goal);
        if !finite {
            errs.push(invalid(
                format!("explorer `{}` has a non-finite matrix entry", e.name),
                "every matrix entry must be a finite number",
            ));
        }
        if !(e.dbar.is_finite() && e.dbar >= 0.0) {
            errs.push(invalid(
                format!("disturbance bound `{}` of `{}` is negative", e.dbar, e.name),
                "set `dbar` to a non-negative number",
            ));
        }
        let z = e.c.nrows();
        for &ax in self.service_axes.iter().chain(self.plane_axes.iter()) {
            if ax >= z {
                errs.push(shape(format!(
                    "output axis `{ax}` is out of range for the `{z}` outputs of `{}`",
                    e.name
                )));
            }
        }
        if e.plant == Plant::Unicycle && (m != 4 || e.b.ncols() != 2) {
            errs.push(
                Diagnostic::error(
                    codes::E0652_SIM_UNICYCLE_SHAPE,
                    format!(
                        "unicycle explorer `{}` needs a planar double integrator, not `{m}` states and `{}` inputs",
                        e.name,
                        e.b.ncols()
                    ),
                )
                .with_help("use the state (x, y, vx, vy) and the input (ax, ay), or plant `linear`"),
            );
        }
    }
}
