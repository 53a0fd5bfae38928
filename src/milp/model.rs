//! The model: variables with bounds and names, named rows `expr (≤|=) rhs`, second-order cones
//! `‖(e₁,…,eₖ)‖₂ ≤ t` over affine expressions, and an objective to minimise.
//!
//! Expressions keep their terms sorted by [`VarId`] with duplicates merged and zero coefficients
//! dropped, so every writer's output is deterministic. [`Model::validate`] checks what the writers
//! and solvers rely on (names, bounds, finite data, variable ids); [`Model::summary`] gives the
//! sizes for a one-line report.

use std::collections::BTreeSet;
use std::fmt;

use crate::diag::{Diagnostic, codes};
use crate::ir::{AtomId, FormulaId};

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
    /// Unique name, e.g. `x0_3(2)` or `b_G1_4` (see [`is_valid_name`] for the characters allowed).
    pub name: String,
    /// Continuous or binary.
    pub kind: VarKind,
    /// Lower bound (may be −∞).
    pub lo: f64,
    /// Upper bound (may be +∞).
    pub hi: f64,
    /// What the variable stands for, when the model came from the encoder. Solvers and
    /// planners read this field (time step, predicate) rather than parsing [`Var::name`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub origin: Option<VarOrigin>,
}

/// The literal of an atom (or of one facet of a disjunctive atom) that a variable encodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub struct AtomLiteral {
    /// The atom.
    pub atom: AtomId,
    /// Whether the literal is the atom's negation.
    pub negated: bool,
    /// 0 for the whole atom, f + 1 for facet f of a disjunctive (non-convex) atom.
    pub facet: u32,
}

/// What a variable of an encoded model stands for (see [`VarOrigin`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Stands {
    /// A relay input; [`VarOrigin::part`] is its index.
    Input,
    /// A relay state; [`VarOrigin::part`] is its index.
    State,
    /// A relay output; [`VarOrigin::part`] is its index.
    Output,
    /// The literal of a formula node or one of its auxiliaries (until prefixes and terms,
    /// selector weights).
    Node(FormulaId),
    /// A selector bit of a compact disjunction of the node; [`VarOrigin::part`] is the bit.
    Selector(FormulaId),
    /// The literal of an atom.
    Atom(AtomLiteral),
    /// An epigraph variable of the effort objective; [`VarOrigin::part`] is the input index.
    Effort,
    /// The robustness variable.
    Robustness,
    /// An auxiliary of the encoding that belongs to no formula node.
    Auxiliary,
}

/// What a variable of an encoded model stands for and when.
///
/// Binaries of models encoded at different steps ℓ with equal origins stand for the same
/// decision (times are absolute), which is what the closed loop's warm start relies on; the
/// continuous auxiliaries of a node need not have unique origins.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub struct VarOrigin {
    /// What the variable stands for.
    pub stands: Stands,
    /// The absolute time step.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time: Option<u32>,
    /// The component (see [`Stands`]); 0 where there is none.
    pub part: u32,
}

impl VarOrigin {
    /// The origin of `stands` at `time`, component 0.
    pub fn at(stands: Stands, time: Option<u32>) -> Self {
        Self {
            stands,
            time,
            part: 0,
        }
    }

    /// The same origin with component `part`.
    pub fn part(self, part: usize) -> Self {
        Self {
            part: u32::try_from(part).unwrap_or(u32::MAX),
            ..self
        }
    }

    /// The same origin without its time step: the variables of one predicate (or node, input,
    /// state) over the horizon share it.
    pub fn group(self) -> Self {
        Self { time: None, ..self }
    }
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
            origin: None,
        });
        VarId(u32::try_from(self.vars.len() - 1).unwrap_or(u32::MAX))
    }

    /// Adds a variable with its origin and returns its id.
    pub fn add_var_from(
        &mut self,
        name: impl Into<String>,
        kind: VarKind,
        (lo, hi): (f64, f64),
        origin: VarOrigin,
    ) -> VarId {
        let v = self.add_var(name, kind, lo, hi);
        self.vars[v.index()].origin = Some(origin);
        v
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
        self.rows
            .iter()
            .map(|r| r.expr.terms().len())
            .sum::<usize>()
            + self
                .cones
                .iter()
                .map(|c| c.t.terms().len() + c.xs.iter().map(|x| x.terms().len()).sum::<usize>())
                .sum::<usize>()
    }
}

/// Sizes of a [`Model`], as printed on stderr by `Display`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Summary {
    /// Number of variables.
    pub variables: usize,
    /// Number of binary variables among them.
    pub binaries: usize,
    /// Number of linear rows.
    pub rows: usize,
    /// Number of second-order cones.
    pub cones: usize,
    /// Non-zero coefficients in rows and cones.
    pub nonzeros: usize,
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} variables ({} binary), {} rows, {} {}, {} non-zeros",
            self.variables,
            self.binaries,
            self.rows,
            self.cones,
            if self.cones == 1 { "cone" } else { "cones" },
            self.nonzeros
        )
    }
}

/// Words that the CPLEX LP format reads as section keywords or bounds (compared ignoring case).
const LP_KEYWORDS: &[&str] = &[
    "bin",
    "binaries",
    "binary",
    "bound",
    "bounds",
    "end",
    "free",
    "gen",
    "general",
    "generals",
    "inf",
    "infinity",
    "integer",
    "integers",
    "max",
    "maximise",
    "maximize",
    "maximum",
    "min",
    "minimise",
    "minimize",
    "minimum",
    "s.t.",
    "semi",
    "semi-continuous",
    "semis",
    "sos",
    "st",
    "subject",
    "such",
];

/// Longest name accepted (the CPLEX LP limit).
const MAX_NAME_LEN: usize = 255;

/// Whether `name` can be written unchanged in CPLEX LP and free MPS files: 1 to 255 ASCII
/// letters, digits and `_ . ( ) { } # @ ! $ % & ? | ~`, not starting with a digit or `.`, and
/// not an LP keyword such as `free`, `inf` or `end`.
pub fn is_valid_name(name: &str) -> bool {
    let allowed = |c: char| c.is_ascii_alphanumeric() || "_.(){}#@!$%&?|~".contains(c);
    let starts_ok = name
        .chars()
        .next()
        .is_some_and(|c| !c.is_ascii_digit() && c != '.');
    starts_ok
        && name.len() <= MAX_NAME_LEN
        && name.chars().all(allowed)
        && !LP_KEYWORDS.iter().any(|k| k.eq_ignore_ascii_case(name))
}

/// Formats a bound or number for a diagnostic message.
fn show(x: f64) -> String {
    if x == f64::INFINITY {
        "+inf".to_owned()
    } else if x == f64::NEG_INFINITY {
        "-inf".to_owned()
    } else {
        format!("{x}")
    }
}

impl Model {
    /// Sizes of the model.
    pub fn summary(&self) -> Summary {
        Summary {
            variables: self.vars.len(),
            binaries: self.n_binaries(),
            rows: self.rows.len(),
            cones: self.cones.len(),
            nonzeros: self.n_nonzeros(),
        }
    }

    /// Whether the model has neither cones nor quadratic objective terms (a MILP).
    pub fn is_linear(&self) -> bool {
        self.cones.is_empty() && self.objective.quadratic.is_empty()
    }

    /// Checks what writers and solvers rely on, reporting the first problem found: every name
    /// valid ([`is_valid_name`]) and unique (variables among themselves, rows and cones together),
    /// bounds not NaN with `lo ≤ hi`, `lo < +∞` and `hi > −∞`, binary bounds 0 or 1, every
    /// coefficient, constant and right-hand side finite, every variable id in range, and the
    /// quadratic terms sorted pairs `(i, j)` with `i ≤ j`, each at most once.
    pub fn validate(&self) -> Result<(), Diagnostic> {
        self.validate_vars()?;
        self.validate_constraint_names()?;
        for row in &self.rows {
            self.validate_expr(&row.expr, "row", &row.name)?;
            if !row.rhs.is_finite() {
                return Err(non_finite("row", &row.name, row.rhs));
            }
        }
        for cone in &self.cones {
            self.validate_expr(&cone.t, "cone", &cone.name)?;
            for x in &cone.xs {
                self.validate_expr(x, "cone", &cone.name)?;
            }
        }
        self.validate_expr(&self.objective.linear, "objective", "objective")?;
        self.validate_quadratic()
    }

    fn validate_vars(&self) -> Result<(), Diagnostic> {
        let mut seen = BTreeSet::new();
        for var in &self.vars {
            check_name("variable", &var.name)?;
            if !seen.insert(var.name.as_str()) {
                return Err(duplicate("variable", &var.name));
            }
            let bounds = format!("[{}, {}]", show(var.lo), show(var.hi));
            if var.lo.is_nan()
                || var.hi.is_nan()
                || var.lo > var.hi
                || var.lo == f64::INFINITY
                || var.hi == f64::NEG_INFINITY
            {
                return Err(Diagnostic::error(
                    codes::E0452_INVALID_BOUNDS,
                    format!("variable `{}` has invalid bounds {bounds}", var.name),
                )
                .with_help("bounds must satisfy lo <= hi with lo < +inf and hi > -inf"));
            }
            let zero_or_one = |x: f64| x == 0.0 || x == 1.0;
            if var.kind == VarKind::Binary && !(zero_or_one(var.lo) && zero_or_one(var.hi)) {
                return Err(Diagnostic::error(
                    codes::E0453_BINARY_BOUNDS,
                    format!("binary variable `{}` has bounds {bounds}", var.name),
                )
                .with_help(
                    "a binary variable's bounds are [0, 1], or [0, 0] or [1, 1] to fix it",
                ));
            }
        }
        Ok(())
    }

    fn validate_constraint_names(&self) -> Result<(), Diagnostic> {
        let mut seen = BTreeSet::new();
        let names = self
            .rows
            .iter()
            .map(|r| ("row", &r.name))
            .chain(self.cones.iter().map(|c| ("cone", &c.name)));
        for (what, name) in names {
            check_name(what, name)?;
            if !seen.insert(name.as_str()) {
                return Err(duplicate(what, name));
            }
        }
        Ok(())
    }

    fn validate_expr(&self, e: &LinExpr, what: &str, name: &str) -> Result<(), Diagnostic> {
        for &(v, c) in e.terms() {
            self.check_var(v, what, name)?;
            if !c.is_finite() {
                return Err(non_finite(what, name, c));
            }
        }
        if !e.constant_part().is_finite() {
            return Err(non_finite(what, name, e.constant_part()));
        }
        Ok(())
    }

    fn check_var(&self, v: VarId, what: &str, name: &str) -> Result<(), Diagnostic> {
        if v.index() < self.vars.len() {
            return Ok(());
        }
        let place = if what == "objective" {
            "the objective".to_owned()
        } else {
            format!("{what} `{name}`")
        };
        Err(Diagnostic::error(
            codes::E0455_UNKNOWN_VAR,
            format!(
                "{place} refers to variable #{} but the model has {} variables",
                v.0,
                self.vars.len()
            ),
        )
        .with_help("this is a bug in mtlc: please report it with the mission that produced it"))
    }

    fn validate_quadratic(&self) -> Result<(), Diagnostic> {
        let mut previous: Option<(VarId, VarId)> = None;
        for &(i, j, q) in &self.objective.quadratic {
            self.check_var(i, "objective", "objective")?;
            self.check_var(j, "objective", "objective")?;
            if !q.is_finite() {
                return Err(non_finite("objective", "objective", q));
            }
            let ordered = i <= j && previous.is_none_or(|p| p < (i, j));
            if !ordered {
                return Err(Diagnostic::error(
                    codes::E0456_BAD_QUADRATIC,
                    format!(
                        "quadratic objective term (`{}`, `{}`) is out of order or repeated",
                        self.var(i).name,
                        self.var(j).name
                    ),
                )
                .with_help("list each pair (i, j) once, with i <= j, sorted by (i, j)"));
            }
            previous = Some((i, j));
        }
        Ok(())
    }
}

fn check_name(what: &str, name: &str) -> Result<(), Diagnostic> {
    if is_valid_name(name) {
        return Ok(());
    }
    Err(Diagnostic::error(
        codes::E0450_INVALID_NAME,
        format!("{what} name `{name}` cannot be written in LP or MPS files"),
    )
    .with_help(
        "use 1 to 255 letters, digits and `_ . ( ) { } # @ ! $ % & ? | ~`, not starting with a \
         digit or `.`, and no LP keyword such as `free`, `inf` or `end`",
    ))
}

fn duplicate(what: &str, name: &str) -> Diagnostic {
    let scope = if what == "variable" {
        "variables"
    } else {
        "rows and cones"
    };
    Diagnostic::error(
        codes::E0451_DUPLICATE_NAME,
        format!("{what} name `{name}` is used twice"),
    )
    .with_help(format!("names must be unique among the {scope} of a model"))
}

fn non_finite(what: &str, name: &str, value: f64) -> Diagnostic {
    let place = if what == "objective" {
        "the objective".to_owned()
    } else {
        format!("{what} `{name}`")
    };
    Diagnostic::error(
        codes::E0454_NON_FINITE,
        format!("{place} has the non-finite coefficient {}", show(value)),
    )
    .with_help("coefficients, constants and right-hand sides must be finite numbers")
}
