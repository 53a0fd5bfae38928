//! The abstract syntax tree: what the user wrote, with spans, before any name is resolved.

use crate::diag::Span;
pub use crate::ir::Cmp;

/// A name as written, with its span.
#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    /// The text of the name.
    pub name: String,
    /// Where it was written.
    pub span: Span,
}

/// A binary arithmetic operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*`
    Mul,
    /// `/`
    Div,
}

/// The point whose output an atom reads.
#[derive(Clone, Debug, PartialEq)]
pub enum PointKind {
    /// `relay`
    Relay,
    /// `est(e)`: the estimated output of explorer `e`.
    Est(Ident),
    /// `pos(e)`: the true output of explorer `e`.
    Pos(Ident),
}

/// A point with its span.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// Which point.
    pub kind: PointKind,
    /// Where it was written.
    pub span: Span,
}

/// The shape of an arithmetic expression.
#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    /// A number literal.
    Number(f64),
    /// A constant, parameter or plain signal.
    Name(Ident),
    /// An output component of a point, `relay.z` or `est(e1).x`.
    Component {
        /// The point.
        point: Point,
        /// The output component.
        component: Ident,
    },
    /// Unary minus.
    Neg(Box<Expr>),
    /// A binary operation.
    Binary {
        /// Operator.
        op: BinOp,
        /// Left operand.
        lhs: Box<Expr>,
        /// Right operand.
        rhs: Box<Expr>,
    },
}

/// An arithmetic expression with its span.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    /// Shape.
    pub kind: ExprKind,
    /// Where it was written.
    pub span: Span,
}

/// A vector literal `[a, b, c]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Vector {
    /// Entries.
    pub items: Vec<Expr>,
    /// Where it was written.
    pub span: Span,
}

/// A matrix literal `[a, b; c, d]`, rows separated by `;`.
#[derive(Clone, Debug, PartialEq)]
pub struct Matrix {
    /// Rows, each a vector of entries.
    pub rows: Vec<Vector>,
    /// Where it was written.
    pub span: Span,
}

/// A closed range `[lo, hi]` of a bounds item.
#[derive(Clone, Debug, PartialEq)]
pub struct Range {
    /// Lower end.
    pub lo: Expr,
    /// Upper end.
    pub hi: Expr,
    /// Where it was written.
    pub span: Span,
}

/// The right-hand side of a `key = value;` item.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// A vector literal.
    Vector(Vector),
    /// A scalar expression (or a bare name such as a model or plant kind).
    Expr(Expr),
}

impl Value {
    /// Where the value was written.
    pub fn span(&self) -> Span {
        match self {
            Value::Vector(v) => v.span,
            Value::Expr(e) => e.span,
        }
    }
}

/// One item of a `relay`, `model` or `explorer` block.
#[derive(Clone, Debug, PartialEq)]
pub enum Item {
    /// `states a, b;`, `inputs u;` or `outputs y;`.
    Names {
        /// `states`, `inputs` or `outputs`.
        key: Ident,
        /// The component names.
        names: Vec<Ident>,
        /// The whole item.
        span: Span,
    },
    /// `A = [..];`, `B = [..];` or `C = [..];`.
    Matrix {
        /// `A`, `B` or `C`.
        key: Ident,
        /// The matrix literal.
        value: Matrix,
        /// The whole item.
        span: Span,
    },
    /// `bounds a, b in [lo, hi];`.
    Bounds {
        /// Component names, or `inputs` / `states` for all of them.
        names: Vec<Ident>,
        /// The range.
        range: Range,
        /// The whole item.
        span: Span,
    },
    /// `key = value;` (`x0`, `model`, `dbar`, `plant`).
    Value {
        /// The key.
        key: Ident,
        /// The value.
        value: Value,
        /// The whole item.
        span: Span,
    },
}

/// The shape of a region literal.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// `box(center [..], size [..])`.
    BoxCenter {
        /// Centre.
        center: Vector,
        /// Edge lengths.
        size: Vector,
    },
    /// `box(lo [..], hi [..])`.
    BoxCorners {
        /// Lower corner.
        lo: Vector,
        /// Upper corner.
        hi: Vector,
    },
    /// `ball(center [..], radius r)`.
    Ball {
        /// Centre.
        center: Vector,
        /// Radius.
        radius: Expr,
    },
    /// `poly(H [..], h [..])`: {y : Hy ≤ h}.
    Poly {
        /// Facet normals.
        h: Matrix,
        /// Offsets.
        rhs: Vector,
    },
}

/// One end of a time interval.
#[derive(Clone, Debug, PartialEq)]
pub struct Time {
    /// The value.
    pub value: Expr,
    /// Whether it carries the `s` suffix (seconds) rather than counting steps.
    pub seconds: bool,
    /// Where it was written.
    pub span: Span,
}

/// A time interval `[lo, hi]` of a temporal operator.
#[derive(Clone, Debug, PartialEq)]
pub struct Interval {
    /// Lower end.
    pub lo: Time,
    /// Upper end.
    pub hi: Time,
    /// Where it was written.
    pub span: Span,
}

/// The shape of a formula.
#[derive(Clone, Debug, PartialEq)]
pub enum FormulaKind {
    /// `true`
    True,
    /// `false`
    False,
    /// `service`
    Service,
    /// `service_paper`
    ServicePaper,
    /// `p in R`, or `p outside R` (the closed complement) when `outside`.
    InRegion {
        /// The point.
        point: Point,
        /// The region name.
        region: Ident,
        /// `outside` instead of `in`.
        outside: bool,
    },
    /// `dist[axes](a, b) ⋈ bound`
    Dist {
        /// Chosen output axes, if any.
        axes: Option<Vec<Ident>>,
        /// First point.
        a: Point,
        /// Second point.
        b: Point,
        /// Comparison.
        cmp: Cmp,
        /// Bound.
        bound: Expr,
    },
    /// `lhs ⋈ rhs` over linear expressions.
    Compare {
        /// Left side.
        lhs: Expr,
        /// Comparison.
        cmp: Cmp,
        /// Right side.
        rhs: Expr,
    },
    /// A reference to a `let` formula.
    LetRef(Ident),
    /// `!φ`
    Not(Box<Formula>),
    /// `φ₁ & … & φₙ` as written (not yet flattened).
    And(Vec<Formula>),
    /// `φ₁ | … | φₙ` as written (not yet flattened).
    Or(Vec<Formula>),
    /// `φ -> ψ`
    Implies(Box<Formula>, Box<Formula>),
    /// `φ U[a,b] ψ` or unbounded `φ U ψ`.
    Until {
        /// Left operand.
        lhs: Box<Formula>,
        /// Right operand.
        rhs: Box<Formula>,
        /// Interval, if given.
        interval: Option<Interval>,
    },
    /// `F[a,b] φ` or `F φ`.
    Eventually {
        /// Interval, if given.
        interval: Option<Interval>,
        /// Operand.
        body: Box<Formula>,
    },
    /// `G[a,b] φ` or `G φ`.
    Always {
        /// Interval, if given.
        interval: Option<Interval>,
        /// Operand.
        body: Box<Formula>,
    },
    /// `φ S[a,b] ψ` or unbounded `φ S ψ` (since).
    Since {
        /// Left operand (holds after the witness).
        lhs: Box<Formula>,
        /// Right operand (the witness, in the past).
        rhs: Box<Formula>,
        /// Interval, if given.
        interval: Option<Interval>,
    },
    /// `O[a,b] φ` or `O φ` (once).
    Once {
        /// Interval, if given.
        interval: Option<Interval>,
        /// Operand.
        body: Box<Formula>,
    },
    /// `H[a,b] φ` or `H φ` (historically).
    Historically {
        /// Interval, if given.
        interval: Option<Interval>,
        /// Operand.
        body: Box<Formula>,
    },
    /// `X φ` (next).
    Next(Box<Formula>),
    /// `Y φ` (previous).
    Prev(Box<Formula>),
}

/// A formula with its span.
#[derive(Clone, Debug, PartialEq)]
pub struct Formula {
    /// Shape.
    pub kind: FormulaKind,
    /// Where it was written.
    pub span: Span,
}

/// The kind of a block declaration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BlockKind {
    /// `relay { .. }`
    Relay,
    /// `model NAME { .. }`
    Model,
    /// `explorer NAME { .. }`
    Explorer,
}

/// A top-level declaration.
#[derive(Clone, Debug, PartialEq)]
pub enum Decl {
    /// `const NAME = expr;`
    Const {
        /// Name.
        name: Ident,
        /// Value.
        value: Expr,
        /// The whole declaration.
        span: Span,
    },
    /// `param NAME = expr;`
    Param {
        /// Parameter name.
        name: Ident,
        /// Value.
        value: Expr,
        /// The whole declaration.
        span: Span,
    },
    /// `relay { .. }`, `model NAME { .. }` or `explorer NAME { .. }`.
    Block {
        /// Which block.
        kind: BlockKind,
        /// The name (`relay` for the relay block).
        name: Ident,
        /// Items in source order.
        items: Vec<Item>,
        /// The whole declaration.
        span: Span,
    },
    /// `signal a, b;`
    Signal {
        /// Signal names.
        names: Vec<Ident>,
        /// The whole declaration.
        span: Span,
    },
    /// `region NAME = shape;`
    Region {
        /// Name.
        name: Ident,
        /// Shape literal.
        shape: Shape,
        /// The whole declaration.
        span: Span,
    },
    /// `goal = [..];`
    Goal {
        /// The goal state.
        value: Vector,
        /// The whole declaration.
        span: Span,
    },
    /// `service over [a, b];`: the output axes the service distance compares.
    ServiceAxes {
        /// Axis names (relay output components).
        axes: Vec<Ident>,
        /// The whole declaration.
        span: Span,
    },
    /// `let NAME = φ;`
    Let {
        /// Name.
        name: Ident,
        /// Formula.
        formula: Formula,
        /// The whole declaration.
        span: Span,
    },
    /// `spec NAME = φ;`
    Spec {
        /// Name.
        name: Ident,
        /// Formula.
        formula: Formula,
        /// The whole declaration.
        span: Span,
    },
    /// `objective minimize ..;`
    Objective(Objective),
    /// `require robustness >= ..;`
    Require(Require),
}

/// The norm named in `effort(NORM, ..)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NormName {
    /// `1`
    One,
    /// `2`
    Two,
    /// `inf`
    Inf,
}

/// A weight matrix of `quadratic(..)`: a matrix literal or `diag [..]`.
#[derive(Clone, Debug, PartialEq)]
pub enum WeightMatrix {
    /// `[a, b; c, d]`
    Full(Matrix),
    /// `diag [a, b]`
    Diag(Vector),
}

/// The kind of an objective term.
#[derive(Clone, Debug, PartialEq)]
pub enum ObjectiveTermKind {
    /// `effort`, `effort(NORM)` or `effort(NORM, weights [..])`.
    Effort {
        /// The norm, default 1.
        norm: Option<NormName>,
        /// Per-input weights, default all 1.
        weights: Option<Vector>,
    },
    /// `quadratic(Q = .., R = ..)`.
    Quadratic {
        /// State weights.
        q: WeightMatrix,
        /// Input weights.
        r: WeightMatrix,
    },
    /// `robustness`, `weak robustness` or `strong robustness`.
    Robustness {
        /// `Some(true)` for `strong`, `Some(false)` for `weak`, `None` when not written.
        strong: Option<bool>,
    },
}

/// One signed, optionally scaled term of an objective.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectiveTerm {
    /// Whether the term is subtracted.
    pub negated: bool,
    /// The coefficient, if written (`0.1 * ..`).
    pub coefficient: Option<Expr>,
    /// The term.
    pub kind: ObjectiveTermKind,
    /// The term's text.
    pub span: Span,
}

/// An objective: `objective (minimize | maximize) term (± term)*;` (the body is also what
/// `--objective` takes).
#[derive(Clone, Debug, PartialEq)]
pub struct Objective {
    /// `maximize` rather than `minimize`.
    pub maximize: bool,
    /// The terms.
    pub terms: Vec<ObjectiveTerm>,
    /// The whole declaration.
    pub span: Span,
}

/// A robustness floor: `require [strong|weak] robustness >= expr;`.
#[derive(Clone, Debug, PartialEq)]
pub struct Require {
    /// As in [`ObjectiveTermKind::Robustness`].
    pub strong: Option<bool>,
    /// ρ_min.
    pub min: Expr,
    /// The whole declaration.
    pub span: Span,
}

/// A parsed mission file: its declarations in source order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mission {
    /// Declarations in source order.
    pub decls: Vec<Decl>,
}
