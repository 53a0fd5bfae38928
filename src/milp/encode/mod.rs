//! The mixed-integer encoder of the progressed spec `[φ]^ℓ₀` (Section IV of the paper).
//!
//! Consumes: a lowered [`ir::Mission`] (no `service` node left), one of its specs, the relay's
//! discrete dynamics (Ā₀, B̄₀), the current step ℓ, the horizon N, the relay's state x₀^ℓ, the
//! atom truth values of the recorded trace up to ℓ and the explorers' predicted estimated outputs
//! ŷᵢ over the horizon — all as numbers ([`EncodeInput`]). Produces: an [`Encoded`] model whose
//! feasible points are exactly the relay input sequences u^ℓ..u^{ℓ+N−1} under which the trace
//! y^0..y^{ℓ+N} weakly satisfies the spec at index 0, with the chosen objective.
//!
//! The exact form (variables, every row family, the big-M derivation) is in `docs/encoding.md`.
//! Stages: negation normal form ([`nnf`]), interval reachability for big-M ([`bigm`]), dynamics
//! and objective ([`dynamics`]), atoms ([`predicate`]), Boolean and temporal expansion
//! ([`formula`]), and a point checker for tests and debugging ([`check`]).

mod bigm;
pub mod check;
mod dynamics;
mod formula;
mod nnf;
mod predicate;

use std::collections::HashMap;

use nalgebra::{DMatrix, DVector};

use crate::diag::{Diagnostic, Diagnostics, codes};
use crate::ir::{self, SpecId};
use crate::milp::{Model, RowOrigin, Stands, VarId, VarKind, VarOrigin};

pub use check::{Violation, check_point};

/// A literal of the encoding: a folded constant or a variable in [0, 1] whose positive value
/// implies that the subformula it stands for holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Lit {
    /// Known truth value (history, beyond the horizon, or decided by the bounds).
    Const(bool),
    /// A model variable.
    Var(VarId),
}

/// Everything the encoder needs, as numbers (no other stage's types).
#[derive(Clone, Copy, Debug)]
pub struct EncodeInput<'a> {
    /// The mission (relay, regions, formulas).
    pub mission: &'a ir::Mission,
    /// The spec to encode.
    pub spec: SpecId,
    /// Ā₀, the relay's discrete state matrix.
    pub a_d: &'a DMatrix<f64>,
    /// B̄₀, the relay's discrete input matrix.
    pub b_d: &'a DMatrix<f64>,
    /// The current step ℓ.
    pub step: u32,
    /// The horizon N; `None` takes the mission's `N` parameter.
    pub horizon: Option<u32>,
    /// The relay's current state x₀^ℓ.
    pub x0: &'a DVector<f64>,
    /// Atom truth values on the recorded trace, `history[atom][j]` for j = 0..=ℓ.
    pub history: &'a [Vec<bool>],
    /// Atom robustness on the recorded trace, `history_rho[atom][j]` for j = 0..=ℓ; read only
    /// when the objective or a floor involves robustness (may be empty otherwise).
    pub history_rho: &'a [Vec<f64>],
    /// The magnitude of the numbers each atom compares on the recorded trace,
    /// `history_scale[atom][j]` for j = 0..=ℓ ([`crate::semantics::atoms::scale`]); read only
    /// under [`MarginScope::Complements`], with `history_rho` (may be empty otherwise).
    pub history_scale: &'a [Vec<f64>],
    /// Predicted estimated outputs, `estimates[explorer][q]` = ŷᵢ at index ℓ+q, q = 0..=N.
    pub estimates: &'a [Vec<DVector<f64>>],
}

pub use crate::ir::{Floor, Norm, Objective, Term, View, Weighted};

/// How distance and ball atoms are encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DistanceEncoding {
    /// One second-order cone with big-M per (atom, index).
    Cone,
    /// A polyhedral inner approximation with the given number of facets per axis pair
    /// (`--distance polyhedral:K`, K ≥ 3).
    Polyhedral(u32),
}

/// Which encoding of disjunctions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoding {
    /// One binary per predicate literal; conjunctions and disjunctions continuous.
    Standard,
    /// Continuous predicate literals; each disjunction of k operands selects one with ⌈log₂ k⌉
    /// binaries.
    Compact,
}

/// Options of the encoder.
#[derive(Clone, Debug, PartialEq)]
pub struct EncodeOptions {
    /// Objective and robustness floor; `None` (the default): the mission's `objective` and
    /// `require` declarations, else Σⱼ ‖u^j‖₁ ([`Objective::effort`]).
    pub objective: Option<Objective>,
    /// Distance atoms. Default: [`DistanceEncoding::Cone`].
    pub distance: DistanceEncoding,
    /// Disjunctions. Default: [`Encoding::Standard`].
    pub encoding: Encoding,
    /// Relative margin μ by which every emitted predicate row and distance cone is tightened:
    /// a·y ≤ b becomes a·y ≤ b − μ(1 + |b|), ‖y − c‖ ≤ r becomes ‖y − c‖ ≤ r − μ(1 + r).
    /// Default 0 (the exact encoding). Planners use [`PLAN_MARGIN`]: without a margin an optimal
    /// plan sits exactly on a predicate's boundary (a vertex of the polyhedral ball, a face of a
    /// box) and the executed trajectory, which differs from the plan by round-off and solver
    /// tolerances (~10⁻⁸), falls just outside. Constant folding and big-M values stay exact.
    pub margin: f64,
    /// Which literals the margin tightens. Default: [`MarginScope::All`].
    pub margin_scope: MarginScope,
}

/// Which literals the planning margin ([`EncodeOptions::margin`]) tightens.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MarginScope {
    /// Every predicate row and distance cone.
    #[default]
    All,
    /// Only the literals of negated atoms (after negation normal form: `!(relay in E)`, the
    /// complement of a ball); an atom that must hold is encoded exactly. For missions whose
    /// required atoms meet in a single point, which any margin cuts away (`specs/paper3d.mtl`:
    /// the 3-D service ball touches D's floor only above the estimate). A literal of the
    /// recorded history (j ≤ ℓ) then holds when it holds within the re-checks' tolerance
    /// [`CHECK_TOL`](crate::semantics::atoms::CHECK_TOL) relative to the numbers it compares
    /// ([`holds_within`](crate::semantics::atoms::holds_within) of
    /// [`EncodeInput::history_rho`] and [`EncodeInput::history_scale`], by polarity): an exact
    /// plan on a boundary is executed off it by round-off and solver tolerances, and without
    /// this the next solve would find its own history violated; a literal read as holding
    /// passes the re-checks by the same rule.
    Complements,
}

impl EncodeOptions {
    /// The objective encoded for `mission`: the option, else the mission's declaration, else
    /// Σⱼ ‖u^j‖₁.
    pub fn objective_for(&self, mission: &ir::Mission) -> Objective {
        self.objective
            .clone()
            .or_else(|| mission.objective.as_ref().map(|o| o.value.clone()))
            .unwrap_or_else(|| Objective::effort(Norm::L1))
    }
}

/// The margin the planners (`mtlc synth`, the closed loop, `mtlc emit`) use.
pub const PLAN_MARGIN: f64 = 1e-6;

impl Default for EncodeOptions {
    fn default() -> Self {
        Self {
            objective: None,
            distance: DistanceEncoding::Cone,
            encoding: Encoding::Standard,
            margin: 0.0,
            margin_scope: MarginScope::All,
        }
    }
}

/// Counts describing an encoding.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct EncodeStats {
    /// Variables.
    pub vars: usize,
    /// Binary variables.
    pub binaries: usize,
    /// Linear rows.
    pub rows: usize,
    /// Second-order cones.
    pub cones: usize,
    /// Non-zero coefficients.
    pub nonzeros: usize,
    /// Literal occurrences folded to a constant (history, beyond the horizon, bounds).
    pub const_literals: usize,
    /// Lookups answered by the memo of (node, index) and (atom, index).
    pub memo_hits: usize,
}

/// The encoded model and the handles a solver's caller needs.
#[derive(Clone, Debug)]
pub struct Encoded {
    /// The model.
    pub model: Model,
    /// Inputs u^{ℓ+q}, q = 0..N−1 (q = 0..=N with output feedthrough D ≠ 0), one variable per
    /// input component.
    pub u: Vec<Vec<VarId>>,
    /// States x^{ℓ+q}, q = 1..=N (entry q−1).
    pub x: Vec<Vec<VarId>>,
    /// Outputs y^{ℓ+q}, q = 1..=N (entry q−1); with feedthrough q = 0..=N (entry q).
    pub y: Vec<Vec<VarId>>,
    /// The spec's literal at index 0 (forced true in the model, or `Const(true)`).
    pub root: Lit,
    /// The robustness variable r, when the objective or a floor involves robustness: in every
    /// feasible point r is at most the spec's robustness (in the objective's view) of the
    /// planned trace, and at the maximum of r they are equal (capped at r's upper bound).
    pub robustness: Option<VarId>,
    /// Counts.
    pub stats: EncodeStats,
}

/// Encodes weak satisfaction of `[φ]^ℓ₀` over the trace y^0..y^{ℓ+N}.
///
/// Errors: no relay, no horizon, inconsistent input shapes, atoms that cannot be planned (plain
/// signals, true explorer positions), unbounded reachable outputs where a big-M is needed, and a
/// spec already violated by the history.
pub fn encode(input: &EncodeInput, opts: &EncodeOptions) -> Result<Encoded, Diagnostics> {
    let objective = opts.objective_for(input.mission);
    let setup = Setup::new(input, opts, &objective)?;
    let mut enc = formula::Enc::new(input, opts, objective, setup).map_err(Diagnostics::from)?;
    enc.run().map_err(Diagnostics::from)
}

/// Validated sizes and the relay.
#[derive(Clone, Debug)]
pub(crate) struct Setup<'a> {
    pub(crate) relay: &'a ir::Relay,
    pub(crate) spec: &'a ir::Spec,
    pub(crate) n: usize,
    pub(crate) ell: usize,
    /// The first planned index: ℓ + 1, or ℓ when the relay's outputs read its inputs (D ≠ 0),
    /// since y^ℓ = C x^ℓ + D u^ℓ depends on the input chosen now.
    pub(crate) first: usize,
}

impl Setup<'_> {
    /// Whether the relay has output feedthrough: then u^ℓ..u^{ℓ+N} are planned (N + 1 inputs,
    /// the last one shaping y^{ℓ+N} only) and y^ℓ is planned, not history.
    pub(crate) fn feedthrough(&self) -> bool {
        self.first == self.ell
    }

    /// The number of planned inputs.
    pub(crate) fn input_steps(&self) -> usize {
        self.n + usize::from(self.feedthrough())
    }
}

impl<'a> Setup<'a> {
    fn new(
        input: &EncodeInput<'a>,
        opts: &EncodeOptions,
        objective: &Objective,
    ) -> Result<Self, Diagnostics> {
        let m = input.mission;
        let mut errs = Diagnostics::new();
        let spec = m.specs.get(input.spec.index());
        if spec.is_none() {
            errs.push(bug(format!(
                "spec index {} out of range",
                input.spec.index()
            )));
        }
        let relay = m.relay.as_ref();
        if relay.is_none() {
            errs.push(
                Diagnostic::error(codes::E0401_NO_RELAY, "the mission declares no relay agent")
                    .with_help("declare the relay whose inputs the plan computes"),
            );
        }
        let n = input
            .horizon
            .or_else(|| m.params.horizon.as_ref().map(|h| h.value));
        if n.is_none_or(|n| n == 0) {
            errs.push(
                Diagnostic::error(codes::E0402_NO_HORIZON, "no planning horizon is given")
                    .with_help("set `param horizon = N` with N > 0 or pass a horizon"),
            );
        }
        let max = crate::limits::MAX_HORIZON;
        if let Some(n) = n.filter(|n| *n > max) {
            errs.push(
                Diagnostic::error(
                    codes::E0408_HORIZON_TOO_LONG,
                    format!("the horizon N = {n} is longer than the limit of {max} steps"),
                )
                .with_help("plan over a shorter horizon: the model grows with N"),
            );
        }
        let (Some(spec), Some(relay), Some(n)) = (spec, relay, n) else {
            return Err(errs);
        };
        let ell = input.step as usize;
        let setup = Setup {
            relay,
            spec,
            n: n as usize,
            ell,
            first: if relay.model.has_feedthrough() {
                ell
            } else {
                ell + 1
            },
        };
        setup.check_shapes(input, opts, objective, &mut errs);
        if errs.has_errors() {
            return Err(errs);
        }
        Ok(setup)
    }

    fn check_shapes(
        &self,
        input: &EncodeInput,
        opts: &EncodeOptions,
        objective: &Objective,
        errs: &mut Diagnostics,
    ) {
        let model = &self.relay.model;
        let (ns, ni, no) = (model.n_states(), model.n_inputs(), model.n_outputs());
        let mut shape = |ok: bool, what: String| {
            if !ok {
                errs.push(
                    Diagnostic::error(codes::E0406_SHAPE, format!("{what} has the wrong shape"))
                        .with_help(format!(
                            "the relay has {ns} states, {ni} inputs and {no} outputs"
                        )),
                );
            }
        };
        shape(
            input.a_d.nrows() == ns && input.a_d.ncols() == ns,
            "the discrete state matrix".into(),
        );
        shape(
            input.b_d.nrows() == ns && input.b_d.ncols() == ni,
            "the discrete input matrix".into(),
        );
        shape(
            model.c.nrows() == no && model.c.ncols() == ns,
            "the relay's output matrix".into(),
        );
        shape(
            model.d.nrows() == no && model.d.ncols() == ni,
            "the relay's feedthrough matrix".into(),
        );
        shape(input.x0.len() == ns, "the relay's current state".into());
        shape(
            self.relay.input_bounds.len() == ni && self.relay.state_bounds.len() == ns,
            "the relay's bounds".into(),
        );
        let atoms = input.mission.formulas.atoms().len();
        shape(
            input.history.len() == atoms && input.history.iter().all(|h| h.len() > self.ell),
            format!(
                "the history ({atoms} atoms by {} samples expected)",
                self.ell + 1
            ),
        );
        let explorers = input.mission.explorers.len();
        shape(
            input.estimates.len() == explorers
                && input.estimates.iter().enumerate().all(|(e, v)| {
                    v.len() > self.n && v.iter().all(|y| y.len() == self.explorer_outputs(input, e))
                }),
            format!(
                "the estimates ({explorers} explorers by {} samples expected)",
                self.n + 1
            ),
        );
        for t in &objective.terms {
            match &t.term {
                Term::Quadratic { q, r } => shape(
                    q.shape() == (ns, ns) && r.shape() == (ni, ni),
                    "the quadratic weights".into(),
                ),
                Term::Effort { weights, .. } => shape(
                    weights.is_empty() || weights.len() == ni,
                    "the effort weights".into(),
                ),
                Term::Robustness(_) => {}
            }
        }
        if objective.robustness_view().is_some() {
            shape(
                input.history_rho.len() == atoms
                    && input.history_rho.iter().all(|h| h.len() > self.ell),
                format!(
                    "the history's robustness ({atoms} atoms by {} samples expected)",
                    self.ell + 1
                ),
            );
        }
        let max = crate::limits::MAX_FACETS;
        if let DistanceEncoding::Polyhedral(k) = opts.distance
            && !(3..=max).contains(&k)
        {
            errs.push(
                Diagnostic::error(
                    codes::E0407_FACETS,
                    format!("a polyhedral distance needs 3 to {max} facets, got `{k}`"),
                )
                .with_help(format!(
                    "use `--distance polyhedral:K` with 3 ≤ K ≤ {max}, or `--distance cone`"
                )),
            );
        }
    }

    fn explorer_outputs(&self, input: &EncodeInput, e: usize) -> usize {
        input
            .mission
            .explorers
            .get(e)
            .map_or(0, |x| input.mission.model_of(x).n_outputs())
    }
}

/// An internal-invariant failure.
pub(crate) fn bug(what: String) -> Diagnostic {
    Diagnostic::error(codes::E0000_BUG, format!("encoder: {what}"))
        .with_help("this is a bug in mtlc; please report it with the mission")
}

/// Time index as a row origin.
pub(crate) fn time(j: usize) -> Option<u32> {
    Some(u32::try_from(j).unwrap_or(u32::MAX))
}

/// Memo tables keyed by (node, index) and (atom, polarity, index, facet).
#[derive(Clone, Debug, Default)]
pub(crate) struct Memo {
    pub(crate) nodes: HashMap<(usize, usize), Lit>,
    pub(crate) atoms: HashMap<(usize, bool, usize, usize), Lit>,
}

/// Adds a literal variable of the given kind in [0, 1].
pub(crate) fn lit_var(model: &mut Model, name: String, kind: VarKind, origin: VarOrigin) -> VarId {
    model.add_var_from(name, kind, (0.0, 1.0), origin)
}

/// The origin of a node's literal (or auxiliary) with the row origin `o`, component `part`.
pub(crate) fn node_var(o: &RowOrigin, part: usize) -> VarOrigin {
    let stands = o.node.map_or(Stands::Auxiliary, Stands::Node);
    VarOrigin::at(stands, o.time).part(part)
}
