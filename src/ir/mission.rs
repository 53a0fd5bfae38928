//! Agents, regions, parameters and specs of a mission, resolved and shape-checked.

use nalgebra::{DMatrix, DVector};

use super::formula::Formulas;
use super::ids::{FormulaId, ModelId};
use crate::diag::Span;

/// A value with the span of the text that gave it.
#[derive(Clone, Debug, PartialEq)]
pub struct Spanned<T> {
    /// The value.
    pub value: T,
    /// Where it was written.
    pub span: Span,
}

impl<T> Spanned<T> {
    /// Pairs a value with a span.
    pub fn new(value: T, span: Span) -> Self {
        Self { value, span }
    }
}

/// Mission parameters (Section V). Absent ones are `None`; analyses that need one report it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Params {
    /// Sampling period T_s in seconds (> 0).
    pub ts: Option<Spanned<f64>>,
    /// Receding horizon N in steps (> 0).
    pub horizon: Option<Spanned<u32>>,
    /// Riccati gain k (> 0).
    pub k: Option<Spanned<f64>>,
    /// Communication radius R (> 0).
    pub comm_radius: Option<Spanned<f64>>,
    /// Goal radius R_f (> 0).
    pub goal_radius: Option<Spanned<f64>>,
    /// Maximum tolerable estimation error V_T (> 0).
    pub v_t: Option<Spanned<f64>>,
    /// Service distance η (≥ 0).
    pub eta: Option<Spanned<f64>>,
    /// Random seed of the disturbances.
    pub seed: Option<Spanned<u64>>,
    /// Step limit of the closed loop.
    pub max_steps: Option<Spanned<u32>>,
}

/// Whether a model's `A`, `B` describe continuous or discrete time.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Time {
    /// ẋ = Ax + Bu, discretised by zero-order hold with `Ts` (the default).
    Continuous,
    /// x⁺ = Ax + Bu, one step per sample (`time = discrete;`, relay only).
    Discrete,
}

/// A linear model ẋ = Ax + Bu (or x⁺ = Ax + Bu), y = Cx + Du with named components.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearModel {
    /// Declared name.
    pub name: Spanned<String>,
    /// State component names (l or m of them).
    pub states: Vec<Spanned<String>>,
    /// Input component names.
    pub inputs: Vec<Spanned<String>>,
    /// Output component names (z of them).
    pub outputs: Vec<Spanned<String>>,
    /// State matrix, states × states.
    pub a: DMatrix<f64>,
    /// Input matrix, states × inputs.
    pub b: DMatrix<f64>,
    /// Output matrix, outputs × states.
    pub c: DMatrix<f64>,
    /// Feedthrough matrix, outputs × inputs (zero unless `D` was declared; relay only).
    pub d: DMatrix<f64>,
    /// Continuous or discrete time.
    pub time: Time,
    /// Span of the whole declaration.
    pub span: Span,
}

impl LinearModel {
    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.states.len()
    }

    /// Number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.inputs.len()
    }

    /// Number of outputs.
    pub fn n_outputs(&self) -> usize {
        self.outputs.len()
    }

    /// Index of the output named `name`.
    pub fn output_index(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|o| o.value == name)
    }

    /// Whether some output reads an input directly (D ≠ 0).
    pub fn has_feedthrough(&self) -> bool {
        self.d.iter().any(|v| *v != 0.0)
    }
}

/// A closed interval `[lo, hi]`; either end may be infinite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Range {
    /// The whole real line.
    pub const FREE: Range = Range {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };
}

/// The relay agent (index 0 in the paper).
#[derive(Clone, Debug, PartialEq)]
pub struct Relay {
    /// Its dynamics; regions live in its output space.
    pub model: LinearModel,
    /// Initial state x₀(0).
    pub x0: DVector<f64>,
    /// Bounds of each input component (`Range::FREE` where none was given).
    pub input_bounds: Vec<Range>,
    /// Bounds of each state component (`Range::FREE` where none was given).
    pub state_bounds: Vec<Range>,
}

/// How an explorer's plant is simulated (the analysis always uses the linear model).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub enum Plant {
    /// The (feedback-linearised) linear model itself.
    Linear,
    /// An under-actuated unicycle (x, y, θ, v) driven through dynamic feedback linearisation.
    Unicycle,
}

/// One explorer.
#[derive(Clone, Debug, PartialEq)]
pub struct Explorer {
    /// Declared name.
    pub name: Spanned<String>,
    /// Its linear model.
    pub model: ModelId,
    /// Initial state xᵢ(0).
    pub x0: DVector<f64>,
    /// Disturbance bound d̄ᵢ (> 0).
    pub dbar: Spanned<f64>,
    /// Plant used by the simulator.
    pub plant: Plant,
    /// Span of the whole declaration.
    pub span: Span,
}

/// A plain named signal (monitoring-only specs over CSV columns).
#[derive(Clone, Debug, PartialEq)]
pub struct Signal {
    /// Declared name (also the CSV column).
    pub name: Spanned<String>,
}

/// The shape of a region of the relay's output space.
#[derive(Clone, Debug, PartialEq)]
pub enum RegionKind {
    /// Axis-aligned box lo ≤ y ≤ hi.
    Box {
        /// Lower corner.
        lo: DVector<f64>,
        /// Upper corner.
        hi: DVector<f64>,
    },
    /// Closed Euclidean ball ‖y − c‖ ≤ r.
    Ball {
        /// Centre.
        center: DVector<f64>,
        /// Radius (≥ 0).
        radius: f64,
    },
    /// Polytope {y : Hy ≤ h}.
    Polytope {
        /// Facet normals, one row per facet.
        h: DMatrix<f64>,
        /// Offsets.
        rhs: DVector<f64>,
    },
}

/// A named region.
#[derive(Clone, Debug, PartialEq)]
pub struct Region {
    /// Declared name.
    pub name: Spanned<String>,
    /// Its shape, of dimension equal to the relay's output count.
    pub kind: RegionKind,
    /// Span of the whole declaration.
    pub span: Span,
}

impl Region {
    /// The dimension of the space the region lives in.
    pub fn dim(&self) -> usize {
        match &self.kind {
            RegionKind::Box { lo, .. } => lo.len(),
            RegionKind::Ball { center, .. } => center.len(),
            RegionKind::Polytope { h, .. } => h.ncols(),
        }
    }
}

/// A named spec `spec NAME = φ`.
#[derive(Clone, Debug, PartialEq)]
pub struct Spec {
    /// Declared name.
    pub name: Spanned<String>,
    /// Root formula.
    pub root: FormulaId,
    /// Span of the whole declaration.
    pub span: Span,
}

/// A named formula `let NAME = φ;` (its node is shared by every use; `check --signal-of NAME`
/// reads it).
#[derive(Clone, Debug, PartialEq)]
pub struct Let {
    /// Declared name.
    pub name: Spanned<String>,
    /// The formula's node.
    pub root: FormulaId,
}

/// A whole lowered mission.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mission {
    /// Mission parameters.
    pub params: Params,
    /// The relay, if declared.
    pub relay: Option<Relay>,
    /// Explorer models, indexed by [`ModelId`].
    pub models: Vec<LinearModel>,
    /// The explorers' common goal state x_g (length = the models' state count).
    pub goal: Option<Spanned<DVector<f64>>>,
    /// Explorers, indexed by [`super::ExplorerId`].
    pub explorers: Vec<Explorer>,
    /// Plain signals, indexed by [`super::SignalId`].
    pub signals: Vec<Signal>,
    /// Regions, indexed by [`super::RegionId`].
    pub regions: Vec<Region>,
    /// All formulas and atoms.
    pub formulas: Formulas,
    /// Named specs, indexed by [`super::SpecId`], in source order.
    pub specs: Vec<Spec>,
    /// The `let` declarations that lowered, in source order.
    pub lets: Vec<Let>,
    /// Relay output components (ascending) that the `service` distance ‖y₀ − ŷᵢ‖ compares, from
    /// `service over [..];`; `None` means all of them.
    pub service_axes: Option<Spanned<Vec<usize>>>,
    /// The declared objective (`objective ..;` and `require ..;`); `None`: the planners' default,
    /// Σ‖u‖₁.
    pub objective: Option<Spanned<super::Objective>>,
}

impl Mission {
    /// The spec called `name`.
    pub fn spec(&self, name: &str) -> Option<&Spec> {
        self.specs.iter().find(|s| s.name.value == name)
    }

    /// The model of explorer `e`.
    pub fn model_of(&self, e: &Explorer) -> &LinearModel {
        &self.models[e.model.index()]
    }
}
