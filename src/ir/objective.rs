//! What a plan minimises: a weighted sum of effort, quadratic and robustness terms, and an
//! optional robustness floor.
//!
//! Written in a mission as `objective minimize ..;` / `objective maximize ..;` and
//! `require robustness >= ..;` (or given with `--objective` / `--require`), lowered here with
//! checked shapes, and read by the encoder ([`crate::milp::encode`]). The sense is folded into
//! the weights: the objective is always minimised, so "maximise robustness" is the term
//! robustness with weight −1.

use nalgebra::DMatrix;

/// The norm of an effort term Σⱼ ‖W u^j‖.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub enum Norm {
    /// ‖·‖₁ (linear epigraph per component).
    L1,
    /// ‖·‖₂ (one second-order cone per step).
    L2,
    /// ‖·‖∞ (linear epigraph per step).
    LInf,
}

/// Which robustness of the pair the checker reports: ρ_W (atoms beyond the trace at +∞) or
/// ρ_S (at −∞).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum View {
    /// ρ_W: the plan must weakly satisfy the spec (the default).
    Weak,
    /// ρ_S: the plan must strongly satisfy the spec within the horizon.
    Strong,
}

/// One term of the objective.
#[derive(Clone, Debug, PartialEq)]
pub enum Term {
    /// Σⱼ ‖diag(w) u^j‖ over the planned inputs (`effort`, `effort(inf)`,
    /// `effort(1, weights [..])`).
    Effort {
        /// The norm.
        norm: Norm,
        /// One non-negative weight per relay input; empty for unit weights.
        weights: Vec<f64>,
    },
    /// Σⱼ x^jᵀ Q x^j over the planned states plus Σⱼ u^jᵀ R u^j over the planned inputs
    /// (`quadratic(Q = [..], R = [..])`); Q and R symmetric positive semidefinite.
    Quadratic {
        /// States × states.
        q: DMatrix<f64>,
        /// Inputs × inputs.
        r: DMatrix<f64>,
    },
    /// The spec's robustness at index 0 in the given view (`robustness`, `strong robustness`).
    Robustness(View),
}

/// A term with its weight (negative for a maximised robustness).
#[derive(Clone, Debug, PartialEq)]
pub struct Weighted {
    /// The weight.
    pub weight: f64,
    /// The term.
    pub term: Term,
}

/// A hard lower bound on the spec's robustness (`require robustness >= ρ_min;`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Floor {
    /// The view.
    pub view: View,
    /// ρ_min ≥ 0.
    pub min: f64,
}

/// The objective of the planning problem: minimise Σ weightᵢ · termᵢ subject to the spec
/// (and the floor).
#[derive(Clone, Debug, PartialEq)]
pub struct Objective {
    /// The terms; empty for a feasibility problem.
    pub terms: Vec<Weighted>,
    /// The robustness floor, if any.
    pub floor: Option<Floor>,
}

impl Objective {
    /// Σⱼ ‖u^j‖ in `norm` with unit weights (the paper's objective with [`Norm::L1`]).
    pub fn effort(norm: Norm) -> Self {
        Self::single(
            1.0,
            Term::Effort {
                norm,
                weights: Vec::new(),
            },
        )
    }

    /// Maximise the robustness in `view`.
    pub fn max_robustness(view: View) -> Self {
        Self::single(-1.0, Term::Robustness(view))
    }

    /// Nothing to minimise.
    pub fn feasibility() -> Self {
        Self {
            terms: Vec::new(),
            floor: None,
        }
    }

    fn single(weight: f64, term: Term) -> Self {
        Self {
            terms: vec![Weighted { weight, term }],
            floor: None,
        }
    }

    /// The robustness view the objective or the floor refers to, if any (lowering makes sure
    /// there is at most one).
    pub fn robustness_view(&self) -> Option<View> {
        self.terms
            .iter()
            .find_map(|t| match t.term {
                Term::Robustness(v) => Some(v),
                _ => None,
            })
            .or(self.floor.map(|f| f.view))
    }
}
