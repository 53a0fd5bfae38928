//! MTL formulas over discrete time, in an arena.
//!
//! The arena holds nodes ([`Node`]) and atomic propositions ([`Atom`]). Lowering desugars `->`
//! into `|`/`!` (nodes marked [`Origin::Indirect`]) and converts intervals given in seconds into
//! steps; `F` and `G` stay first-class because every consumer (semantics, encoder) handles them
//! more efficiently than `true U φ` and `!F!φ`, and so do the past operators `O` and `H` beside
//! `S`. `X φ` is lowered to `F[1,1] φ` and `Y φ` to `O[1,1] φ`. The built-in `service` stays a
//! [`FormulaKind::Service`] node until [`crate::analysis`] knows the dwell-time bounds nᵢ and
//! expands it; consumers downstream of the analysis never see it.

use super::ids::{AtomId, ExplorerId, FormulaId, RegionId, SignalId};
use super::walk::Operands;
use crate::diag::Span;

/// The upper end of a time interval, in steps.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub enum Bound {
    /// `hi` steps after the current index (inclusive).
    Finite(u32),
    /// No upper end (`F φ`, `G φ`, `U` without interval).
    Unbounded,
}

/// A discrete time interval `[lo, hi]` in steps, `lo <= hi`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub struct Interval {
    /// Lower end (inclusive).
    pub lo: u32,
    /// Upper end (inclusive) or unbounded.
    pub hi: Bound,
}

impl Interval {
    /// `[lo, hi]`.
    pub fn bounded(lo: u32, hi: u32) -> Self {
        Self {
            lo,
            hi: Bound::Finite(hi),
        }
    }

    /// `[lo, ∞)`.
    pub fn unbounded(lo: u32) -> Self {
        Self {
            lo,
            hi: Bound::Unbounded,
        }
    }
}

/// Whether a node was written by the user or generated (desugaring, `service` expansion).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub enum Origin {
    /// The node corresponds to text the user wrote at its span.
    Direct,
    /// The node was generated; its span points at the construct it was generated from.
    Indirect,
}

/// Which form of the built-in dwell-time obligation φ_m a `service` node stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub enum ServiceForm {
    /// `service`: ⋀ᵢ G F[0, nᵢ−1] ‖y₀ − ŷᵢ‖ ≤ η — consecutive services at most nᵢ samples apart,
    /// which is what Theorem 4 needs.
    Strict,
    /// `service_paper`: ⋀ᵢ G F[0, nᵢ] ‖y₀ − ŷᵢ‖ ≤ η, the paper's literal form (allows gaps of
    /// nᵢ+1 samples).
    Paper,
}

/// The shape of a formula node.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub enum FormulaKind {
    /// ⊤.
    True,
    /// ⊥.
    False,
    /// An atomic proposition.
    Atom(AtomId),
    /// ¬φ.
    Not(FormulaId),
    /// φ₁ ∧ … ∧ φₙ (n ≥ 2 after lowering).
    And(Vec<FormulaId>),
    /// φ₁ ∨ … ∨ φₙ (n ≥ 2 after lowering).
    Or(Vec<FormulaId>),
    /// φ₁ U_I φ₂.
    Until {
        /// Left operand (must hold before the witness).
        lhs: FormulaId,
        /// Right operand (the witness).
        rhs: FormulaId,
        /// Window relative to the current index.
        interval: Interval,
    },
    /// F_I φ ≡ ⊤ U_I φ.
    Eventually {
        /// Window relative to the current index.
        interval: Interval,
        /// Operand.
        body: FormulaId,
    },
    /// G_I φ ≡ ¬F_I ¬φ.
    Always {
        /// Window relative to the current index.
        interval: Interval,
        /// Operand.
        body: FormulaId,
    },
    /// φ₁ S_I φ₂ (since): a witness of φ₂ at some j′ ∈ j − I, j′ ≥ 0, and φ₁ at every index of
    /// (j′, j].
    Since {
        /// Left operand (must hold after the witness, up to the current index).
        lhs: FormulaId,
        /// Right operand (the witness, in the past).
        rhs: FormulaId,
        /// Window looking back from the current index.
        interval: Interval,
    },
    /// O_I φ ≡ ⊤ S_I φ (once): φ at some index of j − I that is ≥ 0. `Y φ` is O\[1,1\] φ.
    Once {
        /// Window looking back from the current index.
        interval: Interval,
        /// Operand.
        body: FormulaId,
    },
    /// H_I φ ≡ ¬O_I ¬φ (historically): φ at every index of j − I that is ≥ 0 (true on an empty
    /// window). ¬Y¬φ, the weak previous, is H\[1,1\] φ.
    Historically {
        /// Window looking back from the current index.
        interval: Interval,
        /// Operand.
        body: FormulaId,
    },
    /// The built-in service obligation, expanded by the analysis.
    Service(ServiceForm),
}

/// The number of indices past the trace's last one at which the node can still change, from
/// the same number of each operand (`ops`): a past operator's window keeps seeing the trace's
/// samples for its upper bound more steps (for an unbounded window, its lower bound: from then
/// on the window holds the whole trace). Every other node adds nothing; without past operators
/// the number is 0, i.e. every node is constant past the trace. Saturating.
pub fn past_extension(kind: &FormulaKind, ops: &[u64]) -> u64 {
    let m = ops.iter().copied().max().unwrap_or(0);
    match kind {
        FormulaKind::Once { interval, .. }
        | FormulaKind::Historically { interval, .. }
        | FormulaKind::Since { interval, .. } => m.saturating_add(u64::from(match interval.hi {
            Bound::Finite(b) => b,
            Bound::Unbounded => interval.lo,
        })),
        _ => m,
    }
}

impl FormulaKind {
    /// Whether the node looks back in time (`S`, `O`, `H`).
    pub fn is_past(&self) -> bool {
        matches!(
            self,
            FormulaKind::Since { .. } | FormulaKind::Once { .. } | FormulaKind::Historically { .. }
        )
    }
}

/// A formula node with its source span.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Node {
    /// Shape.
    pub kind: FormulaKind,
    /// Source text it came from (for Indirect nodes: the construct that generated it).
    #[serde(skip)]
    pub span: Span,
    /// Written by the user or generated.
    pub origin: Origin,
}

/// A comparison operator of an atom.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub enum Cmp {
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `>`
    Gt,
    /// `>=`
    Ge,
}

/// One scalar signal an atom reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub enum SignalRef {
    /// Output component `k` of the relay (y₀,ₖ).
    Relay(usize),
    /// Output component `k` of explorer `e`'s estimate (ŷₑ,ₖ).
    Est(ExplorerId, usize),
    /// Output component `k` of explorer `e`'s true position (yₑ,ₖ).
    True(ExplorerId, usize),
    /// A plain signal declared with `signal`.
    Plain(SignalId),
}

/// A point in an output space that a region or distance atom reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub enum PosRef {
    /// The relay's output y₀.
    Relay,
    /// Explorer `e`'s estimated output ŷₑ = C x̂ₑ.
    Est(ExplorerId),
    /// Explorer `e`'s true output yₑ = C xₑ.
    True(ExplorerId),
}

/// The shape of an atomic proposition.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub enum AtomKind {
    /// Σₖ cₖ sₖ  ⋈  rhs (terms sorted by signal, merged, no zero coefficient).
    Linear {
        /// Coefficients.
        terms: Vec<(SignalRef, f64)>,
        /// Comparison.
        cmp: Cmp,
        /// Right-hand side.
        rhs: f64,
    },
    /// `p in R`: the point lies in the closed region.
    InRegion {
        /// The point.
        pos: PosRef,
        /// The region (same dimension as the point's output space).
        region: RegionId,
    },
    /// `p outside R`: the point lies in the closed complement of the region (the closure of
    /// its outside; `!(p in R)` is the open complement). On R's boundary both hold.
    Outside {
        /// The point.
        pos: PosRef,
        /// The region (same dimension as the point's output space).
        region: RegionId,
    },
    /// ‖(a − b) restricted to `axes`‖₂ ⋈ bound.
    Dist {
        /// First point.
        a: PosRef,
        /// Second point.
        b: PosRef,
        /// Output components compared (all components unless the user chose some), ascending.
        axes: Vec<usize>,
        /// Comparison.
        cmp: Cmp,
        /// Distance bound (≥ 0).
        bound: f64,
    },
}

/// An atomic proposition with its source span.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Atom {
    /// Shape.
    pub kind: AtomKind,
    /// Source text.
    #[serde(skip)]
    pub span: Span,
}

/// The arena of formula nodes and atoms of one mission.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct Formulas {
    nodes: Vec<Node>,
    atoms: Vec<Atom>,
}

impl Formulas {
    /// An empty arena.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a node and returns its id.
    pub fn add(&mut self, kind: FormulaKind, span: Span, origin: Origin) -> FormulaId {
        self.nodes.push(Node { kind, span, origin });
        FormulaId::from_index(self.nodes.len() - 1)
    }

    /// Adds an atom and returns its id.
    pub fn add_atom(&mut self, kind: AtomKind, span: Span) -> AtomId {
        self.atoms.push(Atom { kind, span });
        AtomId::from_index(self.atoms.len() - 1)
    }

    /// The node `id`.
    pub fn node(&self, id: FormulaId) -> &Node {
        &self.nodes[id.index()]
    }

    /// The shape of node `id`.
    pub fn kind(&self, id: FormulaId) -> &FormulaKind {
        &self.nodes[id.index()].kind
    }

    /// The atom `id`.
    pub fn atom(&self, id: AtomId) -> &Atom {
        &self.atoms[id.index()]
    }

    /// Replaces the shape of node `id` (used by the `service` expansion).
    pub fn replace(&mut self, id: FormulaId, kind: FormulaKind) {
        self.nodes[id.index()].kind = kind;
    }

    /// All nodes, indexed by [`FormulaId`].
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// All atoms, indexed by [`AtomId`].
    pub fn atoms(&self) -> &[Atom] {
        &self.atoms
    }

    /// The operands of node `id`, in order (none for an id outside the arena). Every traversal
    /// of [`super::walk`] goes through this list.
    pub fn children(&self, id: FormulaId) -> Operands<'_> {
        match self.nodes.get(id.index()) {
            Some(n) => Operands::of(&n.kind),
            None => Operands::none(),
        }
    }
}
