//! Formula progression [φ]^ℓ_j (the paper's equation `update_phi`).
//!
//! Consumes: a formula arena, the regions and the history y⁰…y^ℓ as [`Samples`]. Produces a
//! [`Residual`]: atoms at indices ≤ ℓ replaced by ⊤/⊥, simplified (constant folding, flattening
//! of ∧/∨, duplicate removal, double negation), over time-stamped future literals π_j (j > ℓ).
//!
//! A residual is a DAG: its nodes ([`RNode`]) are hash-consed in one arena, so equal subresiduals
//! are one node, duplicates are found by id, and a formula whose `let`s share subformulas
//! progresses in the size of its DAG. \[φ\]^ℓ_j is memoised per (node, j) and computed with the
//! explicit stack of [`walk::demand`], so no formula depth reaches the machine stack.
//!
//! `F`/`G` windows are expanded over their known indices (≤ ℓ); their part after ℓ stays one
//! temporal node anchored at absolute indices (`F@m..b φ`: ∃ j' ∈ [m, b]; `F@m φ` when
//! unbounded), or the single `φ@m` when it is one index. A subformula whose evaluation index is
//! beyond ℓ is kept whole as `φ@j` (its expansion mentions no known index, so nothing folds).
//! Until windows are expanded over their known indices in the linear nested form
//! V(k) = [φ₂]_k ∨ ([φ₁]_k ∧ V(k+1)); their part after ℓ is the anchored node `φ₁ U@m..b φ₂`
//! (∃ j' ∈ [m, b]), and the part of their φ₁-prefix after ℓ an anchored `G@..`. So no work or
//! size depends on an interval's length beyond the history.
//!
//! A past operator (`O`, `H`, `S`) at a known index j reads only indices ≤ j, all known: it
//! folds to ⊤/⊥ when its verdict over the history decides it, and is otherwise expanded over
//! its window (its operands may still reach past ℓ). At a future index it stays `φ@j`.

use std::collections::{BTreeSet, HashMap};
use std::fmt::Write as _;

use super::atoms::{self, Samples, bug};
use super::eval::{Evaluator, Signal, Verdict};
use crate::diag::Diagnostic;
use crate::ir::walk::{self, Step};
use crate::ir::{
    AtomId, Bound, FormulaId, FormulaKind, Formulas, Interval, Mission, Region, print,
};

/// A node of a [`Residual`], in its arena.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct RId(u32);

impl RId {
    /// ⊤ (every arena starts with it).
    const TRUE: RId = RId(0);
    /// ⊥ (every arena's second node).
    const FALSE: RId = RId(1);

    fn index(self) -> usize {
        self.0 as usize
    }
}

/// The shape of a residual node over absolute time indices.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum RNode {
    /// ⊤.
    True,
    /// ⊥.
    False,
    /// The literal π_j: atom `atom` evaluated at the future index `at`.
    Atom {
        /// The atom.
        atom: AtomId,
        /// Absolute time index (> ℓ).
        at: usize,
    },
    /// The arena formula `formula` evaluated at the future index `at` (`φ@j`).
    Node {
        /// The formula.
        formula: FormulaId,
        /// Absolute time index (> ℓ).
        at: usize,
    },
    /// ¬r.
    Not(RId),
    /// r₁ ∧ … ∧ rₙ (n ≥ 2, flattened, no duplicates, no constants).
    And(Vec<RId>),
    /// r₁ ∨ … ∨ rₙ (n ≥ 2, flattened, no duplicates, no constants).
    Or(Vec<RId>),
    /// ∃ j' ∈ [`from`, `to`] (`to = None`: j' ≥ `from`): `body` at j'.
    Eventually {
        /// Operand.
        body: FormulaId,
        /// First absolute index of the window (> ℓ).
        from: usize,
        /// Last absolute index of the window (> `from`), or unbounded.
        to: Option<usize>,
    },
    /// ∀ j' ∈ [`from`, `to`] (`to = None`: j' ≥ `from`): `body` at j'.
    Always {
        /// Operand.
        body: FormulaId,
        /// First absolute index of the window (> ℓ).
        from: usize,
        /// Last absolute index of the window (> `from`), or unbounded.
        to: Option<usize>,
    },
    /// ∃ j' ∈ [`from`, `to`] (`to = None`: j' ≥ `from`): `rhs` at j' and `lhs` on `[from, j')`.
    Until {
        /// Left operand.
        lhs: FormulaId,
        /// Right operand.
        rhs: FormulaId,
        /// First absolute index of the window (> ℓ).
        from: usize,
        /// Last absolute index of the window (> `from`), or unbounded.
        to: Option<usize>,
    },
}

impl RNode {
    fn operands(&self) -> &[RId] {
        match self {
            RNode::Not(r) => std::slice::from_ref(r),
            RNode::And(rs) | RNode::Or(rs) => rs,
            _ => &[],
        }
    }
}

/// A progressed formula: the root of a DAG of [`RNode`]s.
#[derive(Clone, Debug)]
pub struct Residual {
    arena: Arena,
    root: RId,
}

/// Hash-consed residual nodes: equal nodes get equal ids, operands have smaller ids.
#[derive(Clone, Debug)]
struct Arena {
    nodes: Vec<RNode>,
    ids: HashMap<RNode, RId>,
}

impl Default for Arena {
    fn default() -> Self {
        let mut a = Arena {
            nodes: Vec::new(),
            ids: HashMap::new(),
        };
        a.intern(RNode::True);
        a.intern(RNode::False);
        a
    }
}

impl Arena {
    fn intern(&mut self, n: RNode) -> RId {
        if let Some(id) = self.ids.get(&n) {
            return *id;
        }
        let id = RId(u32::try_from(self.nodes.len()).unwrap_or(u32::MAX));
        self.nodes.push(n.clone());
        self.ids.insert(n, id);
        id
    }

    fn get(&self, id: RId) -> &RNode {
        self.nodes.get(id.index()).unwrap_or(&RNode::False)
    }

    /// ¬r, simplified (constants swapped, double negation removed).
    fn not(&mut self, r: RId) -> RId {
        match self.get(r) {
            RNode::True => RId::FALSE,
            RNode::False => RId::TRUE,
            RNode::Not(inner) => *inner,
            _ => self.intern(RNode::Not(r)),
        }
    }

    /// r₁ ∧ … ∧ rₙ (or ∨), flattened, deduplicated (first occurrence kept), folded.
    fn junction(&mut self, parts: &[RId], and: bool) -> RId {
        let (unit, zero) = if and {
            (RId::TRUE, RId::FALSE)
        } else {
            (RId::FALSE, RId::TRUE)
        };
        let mut flat = Vec::new();
        let mut seen = BTreeSet::new();
        for p in parts {
            if *p == zero {
                return zero;
            }
            if *p == unit {
                continue;
            }
            match self.get(*p) {
                RNode::And(inner) if and => flat.extend(inner.iter().filter(|r| seen.insert(**r))),
                RNode::Or(inner) if !and => flat.extend(inner.iter().filter(|r| seen.insert(**r))),
                _ => {
                    if seen.insert(*p) {
                        flat.push(*p);
                    }
                }
            }
        }
        match flat.as_slice() {
            [] => unit,
            [one] => *one,
            _ if and => self.intern(RNode::And(flat)),
            _ => self.intern(RNode::Or(flat)),
        }
    }

    /// The nodes reachable from `root`, operands first.
    fn reachable(&self, root: RId) -> Vec<RId> {
        walk::post_order_by([root], |r, out| {
            out.extend_from_slice(self.get(r).operands())
        })
    }
}

impl Residual {
    /// ⊤ or ⊥.
    pub fn constant(value: bool) -> Residual {
        Residual {
            arena: Arena::default(),
            root: if value { RId::TRUE } else { RId::FALSE },
        }
    }

    /// The root node.
    pub fn root(&self) -> &RNode {
        self.arena.get(self.root)
    }

    /// Node `id` of this residual's arena (an operand of [`Residual::root`] or below it).
    pub fn node(&self, id: RId) -> &RNode {
        self.arena.get(id)
    }

    /// Whether the residual is ⊤.
    pub fn is_true(&self) -> bool {
        self.root == RId::TRUE
    }

    /// Whether the residual is ⊥.
    pub fn is_false(&self) -> bool {
        self.root == RId::FALSE
    }

    fn nodes(&self) -> impl Iterator<Item = &RNode> {
        self.arena
            .reachable(self.root)
            .into_iter()
            .map(|r| self.arena.get(r))
    }

    /// The literals π_j left in the residual, as (atom, absolute index), ascending.
    pub fn literals(&self) -> BTreeSet<(AtomId, usize)> {
        self.nodes()
            .filter_map(|n| match n {
                RNode::Atom { atom, at } => Some((*atom, *at)),
                _ => None,
            })
            .collect()
    }

    /// The whole subformulas left in the residual (`φ@j` nodes), as (formula, absolute index).
    pub fn future_nodes(&self) -> BTreeSet<(FormulaId, usize)> {
        self.nodes()
            .filter_map(|n| match n {
                RNode::Node { formula, at } => Some((*formula, *at)),
                _ => None,
            })
            .collect()
    }

    /// The anchored temporal nodes left in the residual (the parts after ℓ of `F`/`G`/`U`
    /// windows), operands first.
    pub fn anchored(&self) -> Vec<&RNode> {
        self.nodes()
            .filter(|n| {
                matches!(
                    n,
                    RNode::Eventually { .. } | RNode::Always { .. } | RNode::Until { .. }
                )
            })
            .collect()
    }

    /// The verdict of the residual over a trace y⁰…y^H that extends the history (its first ℓ+1
    /// samples are the history and are not read again except through `φ@j` nodes, which read
    /// the trace from index j > ℓ on, and before it through past operators). Literals at j > H are strongly false and weakly true. Each
    /// node is evaluated once.
    pub fn verdict(
        &self,
        formulas: &Formulas,
        regions: &[Region],
        trace: &Samples,
    ) -> Result<Verdict, Diagnostic> {
        let mut c = Cache {
            eval: Evaluator::new(formulas, regions, trace),
            formulas,
            regions,
            trace,
            nodes: HashMap::new(),
            atoms: HashMap::new(),
        };
        let mut values: HashMap<RId, Verdict> = HashMap::new();
        for r in self.arena.reachable(self.root) {
            let get = |x: &RId| {
                values
                    .get(x)
                    .copied()
                    .ok_or_else(|| bug("residual operand evaluated out of order".to_string()))
            };
            let v = match self.arena.get(r) {
                RNode::True => Verdict::Satisfied,
                RNode::False => Verdict::Violated,
                RNode::Atom { atom, at } => c.atom(*atom, *at)?,
                RNode::Node { formula, at } => c.node(*formula)?.at(*at),
                RNode::Not(x) => !get(x)?,
                RNode::And(xs) => {
                    let mut v = Verdict::Satisfied;
                    for x in xs {
                        v = v.min(get(x)?);
                    }
                    v
                }
                RNode::Or(xs) => {
                    let mut v = Verdict::Violated;
                    for x in xs {
                        v = v.max(get(x)?);
                    }
                    v
                }
                RNode::Eventually { body, from, to } => {
                    window_verdict(c.node(*body)?, *from, *to, true)
                }
                RNode::Always { body, from, to } => {
                    window_verdict(c.node(*body)?, *from, *to, false)
                }
                RNode::Until { lhs, rhs, from, to } => {
                    c.node(*lhs)?;
                    c.node(*rhs)?;
                    let (Some(s1), Some(s2)) = (c.nodes.get(lhs), c.nodes.get(rhs)) else {
                        return Err(bug("until operands not cached".to_string()));
                    };
                    let end = s1.constant_from().max(s2.constant_from());
                    let top = to.map_or(end, |t| t.min(end));
                    let mut u = s2.at(top);
                    for k in (*from..top).rev() {
                        u = s2.at(k).max(s1.at(k).min(u));
                    }
                    u
                }
            };
            values.insert(r, v);
        }
        values
            .get(&self.root)
            .copied()
            .ok_or_else(|| bug("residual root not evaluated".to_string()))
    }

    /// The stable text form used by `mtlc debug progress`, naming signals after `mission`.
    /// A non-leaf node used more than once is printed once, as `$k` defined on a following
    /// `where` line, so the text has the size of the DAG.
    pub fn to_text(&self, mission: &Mission) -> String {
        let order = self.arena.reachable(self.root);
        let mut uses: HashMap<RId, usize> = HashMap::new();
        for r in &order {
            for c in self.arena.get(*r).operands() {
                *uses.entry(*c).or_default() += 1;
            }
        }
        let shared: Vec<RId> = order
            .iter()
            .copied()
            .filter(|r| *r != self.root && uses.get(r).copied().unwrap_or(0) > 1)
            .filter(|r| !self.arena.get(*r).operands().is_empty())
            .collect();
        let names: HashMap<RId, usize> = shared
            .iter()
            .enumerate()
            .map(|(i, r)| (*r, i + 1))
            .collect();
        let mut out = String::new();
        self.write(mission, self.root, &names, &mut out);
        for r in &shared {
            let _ = write!(out, "\n  where ${} = ", names.get(r).copied().unwrap_or(0));
            self.write(mission, *r, &names, &mut out);
        }
        out
    }

    /// Writes node `top` (iteratively; nodes in `names` other than `top` by name).
    fn write(&self, m: &Mission, top: RId, names: &HashMap<RId, usize>, out: &mut String) {
        enum Item {
            Node(RId, bool),
            Text(&'static str),
        }
        let f = |id: FormulaId| print::formula(m, id);
        let window = |to: &Option<usize>| to.map_or_else(String::new, |t| format!("..{t}"));
        let mut stack = vec![Item::Node(top, false)];
        while let Some(item) = stack.pop() {
            let (r, wrap) = match item {
                Item::Text(t) => {
                    out.push_str(t);
                    continue;
                }
                Item::Node(r, wrap) => (r, wrap),
            };
            if r != top
                && let Some(k) = names.get(&r)
            {
                let _ = write!(out, "${k}");
                continue;
            }
            let node = self.arena.get(r);
            let wrap = wrap && matches!(node, RNode::And(_) | RNode::Or(_) | RNode::Until { .. });
            if wrap {
                out.push('(');
                stack.push(Item::Text(")"));
            }
            match node {
                RNode::True => out.push_str("true"),
                RNode::False => out.push_str("false"),
                RNode::Atom { atom, at } => {
                    let text = m
                        .formulas
                        .atoms()
                        .get(atom.index())
                        .map_or_else(|| format!("#atom{}", atom.0), |a| print::atom(m, &a.kind));
                    let _ = write!(out, "{{{text}}}@{at}");
                }
                RNode::Node { formula, at } => {
                    let _ = write!(out, "{{{}}}@{at}", f(*formula));
                }
                RNode::Not(x) => {
                    out.push('!');
                    stack.push(Item::Node(*x, true));
                }
                RNode::And(xs) | RNode::Or(xs) => {
                    let op = if matches!(node, RNode::And(_)) {
                        " & "
                    } else {
                        " | "
                    };
                    for (i, x) in xs.iter().enumerate().rev() {
                        stack.push(Item::Node(*x, true));
                        if i > 0 {
                            stack.push(Item::Text(op));
                        }
                    }
                }
                RNode::Eventually { body, from, to } => {
                    let _ = write!(out, "F@{from}{} {{{}}}", window(to), f(*body));
                }
                RNode::Always { body, from, to } => {
                    let _ = write!(out, "G@{from}{} {{{}}}", window(to), f(*body));
                }
                RNode::Until { lhs, rhs, from, to } => {
                    let _ = write!(
                        out,
                        "{{{}}} U@{from}{} {{{}}}",
                        f(*lhs),
                        window(to),
                        f(*rhs)
                    );
                }
            }
        }
    }
}

/// The verdict of an anchored `F` (`any`) or `G` window [from, to] over a verdict signal.
fn window_verdict(s: &Signal<Verdict>, from: usize, to: Option<usize>, any: bool) -> Verdict {
    let end = s.constant_from();
    let v: Vec<Verdict> = (0..end).map(|k| s.at(k)).collect();
    let lo = from.min(end);
    let hi = to.map_or(end, |t| t.saturating_add(1).min(end)).max(lo);
    let mut acc = if any {
        Verdict::Violated
    } else {
        Verdict::Satisfied
    };
    let join = |a: Verdict, b: Verdict| if any { a.max(b) } else { a.min(b) };
    for x in &v[lo..hi] {
        acc = join(acc, *x);
    }
    if to.is_none_or(|t| t >= end) {
        acc = join(acc, s.beyond());
    }
    acc
}

struct Cache<'a> {
    eval: Evaluator<'a>,
    formulas: &'a Formulas,
    regions: &'a [Region],
    trace: &'a Samples,
    nodes: HashMap<FormulaId, Signal<Verdict>>,
    atoms: HashMap<AtomId, Vec<bool>>,
}

impl Cache<'_> {
    fn node(&mut self, id: FormulaId) -> Result<&Signal<Verdict>, Diagnostic> {
        if !self.nodes.contains_key(&id) {
            let s = self.eval.verdicts(id)?;
            self.nodes.insert(id, s);
        }
        self.nodes
            .get(&id)
            .ok_or_else(|| bug(format!("signal of {id:?} not cached")))
    }

    fn atom(&mut self, atom: AtomId, at: usize) -> Result<Verdict, Diagnostic> {
        if at >= self.trace.len() {
            return Ok(Verdict::Undetermined);
        }
        if !self.atoms.contains_key(&atom) {
            let kind = &self
                .formulas
                .atoms()
                .get(atom.index())
                .ok_or_else(|| bug(format!("atom {atom:?} out of range")))?
                .kind;
            let t = atoms::truth(kind, self.regions, self.trace)?;
            self.atoms.insert(atom, t);
        }
        let t = self.atoms.get(&atom).is_some_and(|t| t[at]);
        Ok(if t {
            Verdict::Satisfied
        } else {
            Verdict::Violated
        })
    }
}

/// \[φ\]^ℓ_0 for the history y⁰…y^ℓ (`history.len() = ℓ + 1`; an empty history leaves `φ@0`).
pub fn progress(
    formulas: &Formulas,
    regions: &[Region],
    history: &Samples,
    root: FormulaId,
) -> Result<Residual, Diagnostic> {
    let mut p = Progressor {
        formulas,
        regions,
        history,
        atoms: HashMap::new(),
        arena: Arena::default(),
        memo: HashMap::new(),
        past: HashMap::new(),
    };
    let r = walk::demand(&mut p, (root, 0))?;
    Ok(Residual {
        arena: p.arena,
        root: r,
    })
}

struct Progressor<'a> {
    formulas: &'a Formulas,
    regions: &'a [Region],
    history: &'a Samples,
    atoms: HashMap<AtomId, Vec<bool>>,
    arena: Arena,
    memo: HashMap<(FormulaId, usize), RId>,
    /// Verdicts over the history of the past operators met so far.
    past: HashMap<FormulaId, Signal<Verdict>>,
}

/// [φ]^ℓ_j being computed: operands are requested one at a time, and the frame stops at the
/// first one that decides it.
enum Frame {
    /// Known at the start (constants, atoms at known indices).
    Leaf(RId),
    /// ¬ of its operand.
    Not(FormulaId, usize),
    /// ∧ (`and`) or ∨ of operands, then the anchored part `tail` (if any).
    Gather {
        and: bool,
        needs: Needs,
        parts: Vec<RId>,
        tail: Option<RId>,
    },
    /// An until window, see [`Progressor::until_step`].
    Until(Box<UntilState>),
    /// A past operator at a known index: every operand index it reads is known too, requested
    /// in `keys` order, then combined by [`Progressor::past_value`].
    Past {
        id: FormulaId,
        j: usize,
        keys: Vec<(FormulaId, usize)>,
        got: Vec<RId>,
    },
}

enum Needs {
    At {
        operands: Vec<FormulaId>,
        next: usize,
        j: usize,
    },
    Window {
        body: FormulaId,
        ks: std::ops::Range<usize>,
    },
}

struct UntilState {
    lhs: FormulaId,
    rhs: FormulaId,
    j: usize,
    /// j + the window's lower end.
    lo: usize,
    /// The index of the next backward step is k − 1.
    k: usize,
    v: RId,
    phase: Phase,
    parts: Vec<RId>,
    /// φ₂ at the index of the current backward step.
    r2: RId,
}

#[derive(Clone, Copy, PartialEq)]
enum Phase {
    /// Waiting for φ₂ at the window's last index (v's start).
    Last,
    /// Backward over [lo, start): waiting for φ₂ at k.
    BackRhs,
    /// Backward: waiting for φ₁ at k.
    BackLhs,
    /// Prefix [j, lo) over the known indices: waiting for φ₁ at k.
    Prefix,
}

impl Progressor<'_> {
    fn known(&self, j: usize) -> bool {
        j < self.history.len()
    }

    /// The frame of a past operator `id` at the known index j: its verdict over the history
    /// when that decides it (a past operator reads no index after j, but its operands may
    /// reach past ℓ), else its operands over the window `[max(j − b, 0), j − a]` (for `S`,
    /// `rhs` there, then `lhs` on `(max(j − b, 0), j]`).
    fn past_start(&mut self, id: FormulaId, j: usize) -> Result<Frame, Diagnostic> {
        if !self.past.contains_key(&id) {
            let s = Evaluator::new(self.formulas, self.regions, self.history).verdicts(id)?;
            self.past.insert(id, s);
        }
        let v = self
            .past
            .get(&id)
            .map_or(Verdict::Undetermined, |s| s.at(j));
        if v != Verdict::Undetermined {
            return Ok(Frame::Leaf(if v.strong() { RId::TRUE } else { RId::FALSE }));
        }
        let kind = self.formulas.kind(id);
        let (FormulaKind::Once { interval, .. }
        | FormulaKind::Historically { interval, .. }
        | FormulaKind::Since { interval, .. }) = kind
        else {
            return Err(bug(format!("{id:?} is not a past operator")));
        };
        let Some(top) = j.checked_sub(interval.lo as usize) else {
            return Ok(Frame::Leaf(RId::FALSE));
        };
        let bottom = match interval.hi {
            Bound::Finite(h) => j.saturating_sub(h as usize),
            Bound::Unbounded => 0,
        };
        let keys = match kind {
            FormulaKind::Once { body, .. } | FormulaKind::Historically { body, .. } => {
                (bottom..=top).map(|k| (*body, k)).collect()
            }
            FormulaKind::Since { lhs, rhs, .. } => (bottom..=top)
                .map(|k| (*rhs, k))
                .chain((bottom + 1..=j).map(|k| (*lhs, k)))
                .collect(),
            _ => Vec::new(),
        };
        Ok(Frame::Past {
            id,
            j,
            keys,
            got: Vec::new(),
        })
    }

    /// Combines the operand residuals of a [`Frame::Past`] (in its `keys` order).
    fn past_value(&mut self, id: FormulaId, j: usize, got: &[RId]) -> RId {
        match self.formulas.kind(id) {
            FormulaKind::Once { .. } => self.arena.junction(got, false),
            FormulaKind::Historically { .. } => self.arena.junction(got, true),
            FormulaKind::Since { interval, .. } => {
                let top = j.saturating_sub(interval.lo as usize);
                let bottom = match interval.hi {
                    Bound::Finite(h) => j.saturating_sub(h as usize),
                    Bound::Unbounded => 0,
                };
                let width = top + 1 - bottom;
                let (rhs, lhs) = got.split_at(width.min(got.len()));
                // prefix = ⋀ lhs over (k, j], from k = j down to `bottom`.
                let mut prefix = RId::TRUE;
                let mut terms = Vec::new();
                for k in (bottom..=j).rev() {
                    if k <= top {
                        let r = rhs.get(k - bottom).copied().unwrap_or(RId::FALSE);
                        terms.push(self.arena.junction(&[r, prefix], true));
                    }
                    if k > bottom {
                        let l = lhs.get(k - bottom - 1).copied().unwrap_or(RId::FALSE);
                        prefix = self.arena.junction(&[prefix, l], true);
                    }
                }
                self.arena.junction(&terms, false)
            }
            _ => RId::FALSE,
        }
    }

    /// [φ]_j at a future index j: a literal, a constant or `φ@j`.
    fn future(&mut self, id: FormulaId, j: usize) -> Result<RId, Diagnostic> {
        Ok(match self.formulas.kind(id) {
            FormulaKind::True => RId::TRUE,
            FormulaKind::False => RId::FALSE,
            FormulaKind::Atom(atom) => self.arena.intern(RNode::Atom { atom: *atom, at: j }),
            FormulaKind::Service(_) => return Err(service()),
            _ => self.arena.intern(RNode::Node { formula: id, at: j }),
        })
    }

    /// The part after ℓ of a window of `body` over [from, to]: `body@from` for one index,
    /// else the anchored `F` (`any`) or `G` node.
    fn anchored(
        &mut self,
        body: FormulaId,
        from: usize,
        to: Option<usize>,
        any: bool,
    ) -> Result<RId, Diagnostic> {
        if to == Some(from) {
            return self.future(body, from);
        }
        Ok(self.arena.intern(if any {
            RNode::Eventually { body, from, to }
        } else {
            RNode::Always { body, from, to }
        }))
    }

    fn atom(&mut self, a: AtomId, j: usize) -> Result<bool, Diagnostic> {
        if !self.atoms.contains_key(&a) {
            let kind = &self
                .formulas
                .atoms()
                .get(a.index())
                .ok_or_else(|| bug(format!("atom {a:?} out of range")))?
                .kind;
            let t = atoms::truth(kind, self.regions, self.history)?;
            self.atoms.insert(a, t);
        }
        Ok(self.atoms.get(&a).is_some_and(|t| t[j]))
    }

    /// `G_I body` (`all`) or `F_I body` at j.
    fn window(
        &mut self,
        body: FormulaId,
        j: usize,
        iv: Interval,
        all: bool,
    ) -> Result<Frame, Diagnostic> {
        let lo = j.saturating_add(iv.lo as usize);
        let hi = match iv.hi {
            Bound::Finite(h) => Some(j.saturating_add(h as usize)),
            Bound::Unbounded => None,
        };
        let future = self.history.len();
        let known_end = hi.map_or(future, |h| h.saturating_add(1).min(future));
        let first_future = lo.max(future);
        let tail = if hi.is_none_or(|h| h >= first_future) {
            Some(self.anchored(body, first_future, hi, !all)?)
        } else {
            None
        };
        Ok(Frame::Gather {
            and: all,
            needs: Needs::Window {
                body,
                ks: lo.min(known_end)..known_end,
            },
            parts: Vec::new(),
            tail,
        })
    }

    fn until_start(&mut self, lhs: FormulaId, rhs: FormulaId, j: usize, iv: Interval) -> Frame {
        let lo = j.saturating_add(iv.lo as usize);
        let future = self.history.len();
        let m = lo.max(future);
        let mut state = UntilState {
            lhs,
            rhs,
            j,
            lo,
            k: m,
            v: RId::FALSE,
            phase: Phase::BackRhs,
            parts: Vec::new(),
            r2: RId::FALSE,
        };
        match iv.hi {
            Bound::Finite(h) => {
                let hi = j.saturating_add(h as usize);
                if hi < future || hi == m {
                    state.k = hi;
                    state.phase = Phase::Last;
                } else {
                    state.v = self.arena.intern(RNode::Until {
                        lhs,
                        rhs,
                        from: m,
                        to: Some(hi),
                    });
                }
            }
            Bound::Unbounded => {
                state.v = self.arena.intern(RNode::Until {
                    lhs,
                    rhs,
                    from: m,
                    to: None,
                });
            }
        }
        Frame::Until(Box::new(state))
    }

    /// Advances an until frame: v from the window's last index (or its anchored future part)
    /// backward over [lo, start) as V(k) = φ₂(k) ∨ (φ₁(k) ∧ V(k+1)), then the φ₁-prefix over
    /// [j, lo): its known indices one by one, its future part as one anchored `G`.
    fn until_step(
        &mut self,
        u: &mut UntilState,
        input: Option<RId>,
    ) -> Result<Step<(FormulaId, usize), RId>, Diagnostic> {
        if let Some(x) = input {
            match u.phase {
                Phase::Last => {
                    u.v = x;
                    u.phase = Phase::BackRhs;
                }
                Phase::BackRhs => {
                    if x == RId::TRUE {
                        u.v = RId::TRUE;
                    } else {
                        u.r2 = x;
                        u.phase = Phase::BackLhs;
                        return Ok(Step::Need((u.lhs, u.k)));
                    }
                }
                Phase::BackLhs => {
                    let and = self.arena.junction(&[x, u.v], true);
                    u.v = self.arena.junction(&[u.r2, and], false);
                    u.phase = Phase::BackRhs;
                }
                Phase::Prefix => {
                    if x == RId::FALSE {
                        return Ok(Step::Done(RId::FALSE));
                    }
                    u.parts.push(x);
                    u.k += 1;
                }
            }
        } else if u.phase == Phase::Last {
            return Ok(Step::Need((u.rhs, u.k)));
        }
        if u.phase == Phase::BackRhs {
            if u.k > u.lo {
                u.k -= 1;
                return Ok(Step::Need((u.rhs, u.k)));
            }
            u.phase = Phase::Prefix;
            u.k = u.j;
        }
        let future = self.history.len();
        if u.k < u.lo.min(future) {
            return Ok(Step::Need((u.lhs, u.k)));
        }
        if u.lo > u.j.max(future) {
            let p = self.anchored(u.lhs, u.j.max(future), Some(u.lo - 1), false)?;
            u.parts.push(p);
        }
        u.parts.push(u.v);
        let parts = std::mem::take(&mut u.parts);
        Ok(Step::Done(self.arena.junction(&parts, true)))
    }
}

impl walk::Demand for Progressor<'_> {
    type Key = (FormulaId, usize);
    type Value = RId;
    type Frame = Frame;
    type Error = Diagnostic;

    fn ready(&mut self, (id, j): (FormulaId, usize)) -> Result<Option<RId>, Diagnostic> {
        if id.index() >= self.formulas.nodes().len() {
            return Err(bug(format!("formula {id:?} out of range")));
        }
        if !self.known(j) {
            return self.future(id, j).map(Some);
        }
        Ok(self.memo.get(&(id, j)).copied())
    }

    fn start(&mut self, (id, j): (FormulaId, usize)) -> Result<Frame, Diagnostic> {
        Ok(match self.formulas.kind(id) {
            FormulaKind::True => Frame::Leaf(RId::TRUE),
            FormulaKind::False => Frame::Leaf(RId::FALSE),
            FormulaKind::Atom(a) => Frame::Leaf(if self.atom(*a, j)? {
                RId::TRUE
            } else {
                RId::FALSE
            }),
            FormulaKind::Not(c) => Frame::Not(*c, j),
            FormulaKind::And(cs) | FormulaKind::Or(cs) => Frame::Gather {
                and: matches!(self.formulas.kind(id), FormulaKind::And(_)),
                needs: Needs::At {
                    operands: cs.clone(),
                    next: 0,
                    j,
                },
                parts: Vec::new(),
                tail: None,
            },
            FormulaKind::Eventually { interval, body } => {
                self.window(*body, j, *interval, false)?
            }
            FormulaKind::Always { interval, body } => self.window(*body, j, *interval, true)?,
            FormulaKind::Until { lhs, rhs, interval } => self.until_start(*lhs, *rhs, j, *interval),
            FormulaKind::Once { .. }
            | FormulaKind::Historically { .. }
            | FormulaKind::Since { .. } => self.past_start(id, j)?,
            FormulaKind::Service(_) => return Err(service()),
        })
    }

    fn resume(
        &mut self,
        frame: &mut Frame,
        input: Option<RId>,
    ) -> Result<Step<(FormulaId, usize), RId>, Diagnostic> {
        match frame {
            Frame::Leaf(r) => Ok(Step::Done(*r)),
            Frame::Not(c, j) => Ok(match input {
                None => Step::Need((*c, *j)),
                Some(x) => Step::Done(self.arena.not(x)),
            }),
            Frame::Gather {
                and,
                needs,
                parts,
                tail,
            } => {
                let zero = if *and { RId::FALSE } else { RId::TRUE };
                if let Some(x) = input {
                    if x == zero {
                        return Ok(Step::Done(zero));
                    }
                    parts.push(x);
                }
                let next = match needs {
                    Needs::At { operands, next, j } => {
                        let c = operands.get(*next).copied();
                        *next += 1;
                        c.map(|c| (c, *j))
                    }
                    Needs::Window { body, ks } => ks.next().map(|k| (*body, k)),
                };
                if let Some(key) = next {
                    return Ok(Step::Need(key));
                }
                parts.extend(tail.take());
                Ok(Step::Done(self.arena.junction(parts, *and)))
            }
            Frame::Until(u) => self.until_step(u, input),
            Frame::Past { id, j, keys, got } => {
                got.extend(input);
                match keys.get(got.len()) {
                    Some(key) => Ok(Step::Need(*key)),
                    None => Ok(Step::Done(self.past_value(*id, *j, got))),
                }
            }
        }
    }

    fn finish(&mut self, key: (FormulaId, usize), value: &RId) {
        self.memo.insert(key, *value);
    }
}

fn service() -> Diagnostic {
    bug("`service` reached the semantics unexpanded".to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diag::Span;
    use crate::ir::{AtomKind, Cmp, Origin, Signal, SignalId, SignalRef, Spanned};

    fn setup() -> (Mission, FormulaId, FormulaId, FormulaId) {
        let mut m = Mission::default();
        m.signals.push(Signal {
            name: Spanned::new("x".to_string(), Span::default()),
        });
        let sp = Span::default();
        let f = &mut m.formulas;
        let a = f.add_atom(
            AtomKind::Linear {
                terms: vec![(SignalRef::Plain(SignalId(0)), 2.0)],
                cmp: Cmp::Gt,
                rhs: 0.0,
            },
            sp,
        );
        let p = f.add(FormulaKind::Atom(a), sp, Origin::Direct);
        let f2 = f.add(
            FormulaKind::Eventually {
                interval: Interval::bounded(0, 2),
                body: p,
            },
            sp,
            Origin::Direct,
        );
        let g = f.add(
            FormulaKind::Always {
                interval: Interval::unbounded(0),
                body: f2,
            },
            sp,
            Origin::Direct,
        );
        let u = f.add(
            FormulaKind::Until {
                lhs: p,
                rhs: f2,
                interval: Interval::unbounded(1),
            },
            sp,
            Origin::Direct,
        );
        (m, p, g, u)
    }

    fn history(xs: &[f64]) -> Samples {
        let mut s = Samples::new(xs.len());
        s.insert(SignalRef::Plain(SignalId(0)), xs.to_vec())
            .unwrap();
        s
    }

    #[test]
    fn unbounded_always_keeps_an_anchored_residual() {
        let (m, _, g, _) = setup();
        let r = progress(&m.formulas, &[], &history(&[-1.0, 1.0, -1.0]), g).unwrap();
        assert_eq!(r.to_text(&m), "F@3..4 {2*x > 0} & G@3 {F[0, 2] 2*x > 0}");
        assert!(r.literals().is_empty());
        assert_eq!(r.anchored().len(), 2);
        let r = progress(&m.formulas, &[], &history(&[-1.0, -1.0, -1.0]), g).unwrap();
        assert!(r.is_false());
    }

    #[test]
    fn unbounded_until_and_empty_history() {
        let (m, p, _, u) = setup();
        let r = progress(&m.formulas, &[], &history(&[]), u).unwrap();
        assert_eq!(r.root(), &RNode::Node { formula: u, at: 0 });
        let r = progress(&m.formulas, &[], &history(&[1.0]), u).unwrap();
        assert_eq!(r.to_text(&m), "{2*x > 0} U@1 {F[0, 2] 2*x > 0}");
        assert_eq!(r.anchored().len(), 1);
        let r = progress(&m.formulas, &[], &history(&[1.0, -1.0]), u).unwrap();
        assert_eq!(r.to_text(&m), "F@2..3 {2*x > 0}");
        let r = progress(&m.formulas, &[], &history(&[1.0, 1.0]), u).unwrap();
        assert!(r.is_true(), "F[0,2] holds at 1 with lhs at 0");
        let r = progress(&m.formulas, &[], &history(&[-1.0]), p).unwrap();
        assert!(r.is_false());
    }

    fn until_mission(lo: u32, hi: u32) -> (Mission, FormulaId, FormulaId, FormulaId) {
        let mut m = Mission::default();
        m.signals.push(Signal {
            name: Spanned::new("x".to_string(), Span::default()),
        });
        let sp = Span::default();
        let f = &mut m.formulas;
        let a = f.add_atom(
            AtomKind::Linear {
                terms: vec![(SignalRef::Plain(SignalId(0)), 1.0)],
                cmp: Cmp::Ge,
                rhs: 0.0,
            },
            sp,
        );
        let p = f.add(FormulaKind::Atom(a), sp, Origin::Direct);
        let q = f.add(FormulaKind::Not(p), sp, Origin::Direct);
        let u = f.add(
            FormulaKind::Until {
                lhs: p,
                rhs: q,
                interval: Interval::bounded(lo, hi),
            },
            sp,
            Origin::Direct,
        );
        (m, p, q, u)
    }

    #[test]
    fn bounded_until_keeps_its_future_part_anchored() {
        let (m, p, q, u) = until_mission(0, 100_000);
        let r = progress(&m.formulas, &[], &history(&[1.0, 2.0]), u).unwrap();
        assert_eq!(
            r.root(),
            &RNode::Until {
                lhs: p,
                rhs: q,
                from: 2,
                to: Some(100_000)
            }
        );
        assert_eq!(r.anchored().len(), 1);
        let mut xs = vec![1.0; 50];
        xs.push(-1.0);
        let whole = history(&xs);
        assert_eq!(
            r.verdict(&m.formulas, &[], &whole).unwrap(),
            Verdict::Satisfied
        );
        let short = history(&xs[..10]);
        assert_eq!(
            r.verdict(&m.formulas, &[], &short).unwrap(),
            Verdict::Undetermined
        );
    }

    #[test]
    fn huge_lower_ends_anchor_the_prefix_instead_of_listing_it() {
        let (m, _, _, u) = until_mission(u32::MAX - 1, u32::MAX);
        let r = progress(&m.formulas, &[], &history(&[1.0, 2.0]), u).unwrap();
        let last = u32::MAX as usize;
        assert_eq!(
            r.to_text(&m),
            format!(
                "G@2..{} {{x >= 0}} & ({{x >= 0}} U@{}..{last} {{!x >= 0}})",
                last - 2,
                last - 1
            )
        );
        let r = progress(&m.formulas, &[], &history(&[1.0, -2.0]), u).unwrap();
        assert!(r.is_false(), "x < 0 at 1 breaks the prefix");
    }

    #[test]
    fn shared_and_deep_formulas_progress_in_the_size_of_their_dag() {
        let (mut m, p, _, _) = setup();
        let sp = Span::default();
        let mut id = p;
        // f_i = F[0,1] f_{i-1} | G[0,1] f_{i-1}: 2^60 nodes as a tree.
        for _ in 0..60 {
            let a = m.formulas.add(
                FormulaKind::Eventually {
                    interval: Interval::bounded(0, 1),
                    body: id,
                },
                sp,
                Origin::Direct,
            );
            let b = m.formulas.add(
                FormulaKind::Always {
                    interval: Interval::bounded(0, 1),
                    body: id,
                },
                sp,
                Origin::Direct,
            );
            id = m
                .formulas
                .add(FormulaKind::Or(vec![a, b]), sp, Origin::Direct);
        }
        let h = history(&[1.0, -1.0, 1.0, -1.0, 1.0]);
        let r = progress(&m.formulas, &[], &h, id).unwrap();
        assert!(r.to_text(&m).len() < 1_000_000);
        for _ in 0..100_000 {
            id = m.formulas.add(FormulaKind::Not(id), sp, Origin::Direct);
        }
        let f = m.formulas.clone();
        let t = std::thread::Builder::new()
            .stack_size(256 * 1024)
            .spawn(move || progress(&f, &[], &h, id).map(|r| r.literals().len()))
            .unwrap()
            .join()
            .unwrap();
        assert!(t.is_ok());
    }

    #[test]
    fn simplification_folds_and_dedups() {
        let mut a = Arena::default();
        let x = a.intern(RNode::Atom {
            atom: AtomId(0),
            at: 3,
        });
        let nn = {
            let n = a.not(x);
            a.not(n)
        };
        assert_eq!(nn, x);
        let inner = a.junction(&[x, nn], true);
        assert_eq!(inner, x);
        assert_eq!(a.junction(&[RId::TRUE, x, inner], true), x);
        assert_eq!(a.junction(&[x, RId::TRUE], false), RId::TRUE);
        assert_eq!(a.junction(&[], true), RId::TRUE);
        assert_eq!(a.junction(&[], false), RId::FALSE);
        let y = a.intern(RNode::Atom {
            atom: AtomId(1),
            at: 3,
        });
        let xy = a.junction(&[x, y], true);
        assert_eq!(a.junction(&[y, x], true), a.intern(RNode::And(vec![y, x])));
        assert_eq!(
            a.junction(&[xy, y, x], true),
            xy,
            "flattened, duplicates dropped"
        );
    }
}
