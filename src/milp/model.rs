//! The model: variables with bounds and names, named rows `expr (≤|=) rhs`, second-order cones
//! `‖(e₁,…,eₖ)‖₂ ≤ t` over affine expressions, and an objective to minimise.
//!
//! Expressions keep their terms sorted by [`VarId`] with duplicates merged and zero coefficients
//! dropped, so every writer's output is deterministic.

use crate::ir::FormulaId;

/// A variable of a [`Model`], handed out in creation order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub struct VarId(pub u32);

impl VarId {
    /// Index into [`Model::vars`].
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Continuous or binary.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum VarKind {
    /// Real-valued within its bounds.
    Continuous,
    /// 0 or 1 (its bounds are within [0, 1]).
    Binary,
}

/// A variable definition.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Var {
    /// Unique name, e.g. `x0_3[2]` or `b_G1_4`.
    pub name: String,
    /// Continuous or binary.
    pub kind: VarKind,
    /// Lower bound (may be −∞).
    pub lo: f64,
    /// Upper bound (may be +∞).
    pub hi: f64,
}

/// An affine expression Σ cᵢ vᵢ + constant, terms sorted by variable and merged.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct LinExpr {
    terms: Vec<(VarId, f64)>,
    constant: f64,
}

impl LinExpr {
    /// The zero expression.
    pub fn new() -> Self {
        Self::default()
    }

    /// The constant expression `c`.
    pub fn constant(c: f64) -> Self {
        Self {
            terms: Vec::new(),
            constant: c,
        }
    }

    /// The expression `c·v`.
    pub fn term(v: VarId, c: f64) -> Self {
        Self::from_terms([(v, c)], 0.0)
    }

    /// Builds an expression from terms in any order (sorted and merged here).
    pub fn from_terms(terms: impl IntoIterator<Item = (VarId, f64)>, constant: f64) -> Self {
        let mut t: Vec<(VarId, f64)> = terms.into_iter().collect();
        t.sort_by_key(|(v, _)| *v);
        let mut merged: Vec<(VarId, f64)> = Vec::with_capacity(t.len());
        for (v, c) in t {
            match merged.last_mut() {
                Some((lv, lc)) if *lv == v => *lc += c,
                _ => merged.push((v, c)),
            }
        }
        merged.retain(|(_, c)| *c != 0.0);
        Self {
            terms: merged,
            constant,
        }
    }

    /// Adds `c·v`.
    pub fn add_term(&mut self, v: VarId, c: f64) {
        match self.terms.binary_search_by_key(&v, |(w, _)| *w) {
            Ok(i) => {
                self.terms[i].1 += c;
                if self.terms[i].1 == 0.0 {
                    self.terms.remove(i);
                }
            }
            Err(i) => {
                if c != 0.0 {
                    self.terms.insert(i, (v, c));
                }
            }
        }
    }

    /// Adds `scale · other`.
    pub fn add_scaled(&mut self, other: &LinExpr, scale: f64) {
        let terms = self
            .terms
            .iter()
            .copied()
            .chain(other.terms.iter().map(|(v, c)| (*v, c * scale)));
        let constant = self.constant + scale * other.constant;
        *self = Self::from_terms(terms.collect::<Vec<_>>(), constant);
    }

    /// Adds a constant.
    pub fn add_constant(&mut self, c: f64) {
        self.constant += c;
    }

    /// The terms, sorted by variable.
    pub fn terms(&self) -> &[(VarId, f64)] {
        &self.terms
    }

    /// The constant part.
    pub fn constant_part(&self) -> f64 {
        self.constant
    }

    /// Value at a point (`x[v.index()]` is the value of `v`).
    pub fn eval(&self, x: &[f64]) -> f64 {
        self.constant
            + self
                .terms
                .iter()
                .map(|(v, c)| c * x[v.index()])
                .sum::<f64>()
    }
}

/// `≤` or `=`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Sense {
    /// expr ≤ rhs.
    Le,
    /// expr = rhs.
    Eq,
}

/// What part of the encoding a row or cone comes from (fixes the section it is printed in).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    /// Agent dynamics and outputs.
    Dynamics,
    /// Atomic predicates (big-M rows, distance cones).
    Predicate,
    /// Conjunctions.
    And,
    /// Disjunctions.
    Or,
    /// Temporal windows (F, G, U).
    Window,
    /// Input and state bounds.
    Bound,
    /// Epigraph rows of the objective (norms).
    Objective,
}

/// Where a row or cone came from.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RowOrigin {
    /// The part of the encoding.
    pub role: Role,
    /// The formula node, for formula rows.
    pub node: Option<FormulaId>,
    /// The time index, where there is one.
    pub time: Option<u32>,
}

/// A named linear row `expr (≤|=) rhs` (the expression's constant is folded into `rhs` by the
/// writers).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Row {
    /// Unique name.
    pub name: String,
    /// Where it came from.
    pub origin: RowOrigin,
    /// Left-hand side.
    pub expr: LinExpr,
    /// ≤ or =.
    pub sense: Sense,
    /// Right-hand side.
    pub rhs: f64,
}

/// A second-order cone ‖(x₁,…,xₖ)‖₂ ≤ t over affine expressions.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Cone {
    /// Unique name.
    pub name: String,
    /// Where it came from.
    pub origin: RowOrigin,
    /// The bound t.
    pub t: LinExpr,
    /// The vector whose norm is bounded.
    pub xs: Vec<LinExpr>,
}

/// The objective: minimise `linear + Σ q·vᵢ·vⱼ` (quadratic part convex, each pair once, i ≤ j).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct Objective {
    /// Linear part (and constant).
    pub linear: LinExpr,
    /// Quadratic terms (i, j, q) with i ≤ j, sorted.
    pub quadratic: Vec<(VarId, VarId, f64)>,
}

/// A mixed-integer (second-order cone) model; always a minimisation.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct Model {
    /// Variables, indexed by [`VarId`].
    pub vars: Vec<Var>,
    /// Linear rows.
    pub rows: Vec<Row>,
    /// Second-order cones.
    pub cones: Vec<Cone>,
    /// Objective to minimise.
    pub objective: Objective,
}

impl Model {
    /// An empty model.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a variable and returns its id.
    pub fn add_var(&mut self, name: impl Into<String>, kind: VarKind, lo: f64, hi: f64) -> VarId {
        self.vars.push(Var {
            name: name.into(),
            kind,
            lo,
            hi,
        });
        VarId(u32::try_from(self.vars.len() - 1).unwrap_or(u32::MAX))
    }

    /// Adds a row.
    pub fn add_row(
        &mut self,
        name: impl Into<String>,
        origin: RowOrigin,
        expr: LinExpr,
        sense: Sense,
        rhs: f64,
    ) {
        self.rows.push(Row {
            name: name.into(),
            origin,
            expr,
            sense,
            rhs,
        });
    }

    /// Adds a cone ‖xs‖₂ ≤ t.
    pub fn add_cone(
        &mut self,
        name: impl Into<String>,
        origin: RowOrigin,
        t: LinExpr,
        xs: Vec<LinExpr>,
    ) {
        self.cones.push(Cone {
            name: name.into(),
            origin,
            t,
            xs,
        });
    }

    /// The variable `v`.
    pub fn var(&self, v: VarId) -> &Var {
        &self.vars[v.index()]
    }

    /// Number of binary variables.
    pub fn n_binaries(&self) -> usize {
        self.vars
            .iter()
            .filter(|v| v.kind == VarKind::Binary)
            .count()
    }

    /// Number of non-zero coefficients in rows and cones.
    pub fn n_nonzeros(&self) -> usize {
        self.rows.iter().map(|r| r.expr.terms().len()).sum::<usize>()
            + self
                .cones
                .iter()
                .map(|c| c.t.terms().len() + c.xs.iter().map(|x| x.terms().len()).sum::<usize>())
                .sum::<usize>()
    }
}
