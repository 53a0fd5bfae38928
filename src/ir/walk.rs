//! The formula traversal layer: every pass over a formula goes through here.
//!
//! Consumes: a [`Formulas`] arena (or any graph of `Copy` keys). Produces: visiting orders,
//! per-node tables and demand-driven evaluations, all with an explicit stack and each node (or
//! key) visited once, so that
//!
//! - a formula nested 10⁶ deep needs no more machine stack than a flat one, and
//! - a formula whose `let`s share subformulas (a DAG whose tree expansion is exponential) costs
//!   time and memory in the size of the DAG, not of the tree.
//!
//! The pieces, smallest first:
//!
//! - [`Formulas::children`] lists a node's operands without allocating ([`Operands`]).
//! - [`Formulas::post_order`] and the generic [`post_order_by`]: every key reachable from the
//!   roots once, operands before the nodes that use them.
//! - [`fold`]: a bottom-up value per node over a post-order, kept in a dense table that later
//!   calls extend (so lowering measures each new `let` in time proportional to its new nodes).
//! - [`Measure`] and [`measure`]: depth and expanded (tree) size, saturating, for the lowering
//!   budget (E0225).
//! - [`Demand`] and [`demand`]: memoised evaluation where a node's computation asks for the values
//!   it needs one at a time (and may stop early), as a resumable frame on an explicit stack. The
//!   encoder's literals z(φ, j) and the progression \[φ\]^ℓ_j are evaluated this way.
//!
//! New operators need one line in [`Formulas::children`]; every traversal then covers them.

use std::collections::HashSet;
use std::hash::Hash;

use super::formula::{FormulaKind, Formulas};
use super::ids::FormulaId;

/// The operands of one node, in order (see [`Formulas::children`]).
#[derive(Clone, Debug)]
pub struct Operands<'a> {
    inner: OperandsInner<'a>,
}

#[derive(Clone, Debug)]
enum OperandsInner<'a> {
    Slice(std::slice::Iter<'a, FormulaId>),
    Pair(std::array::IntoIter<FormulaId, 2>),
}

impl<'a> Operands<'a> {
    pub(super) fn none() -> Self {
        Self {
            inner: OperandsInner::Slice([].iter()),
        }
    }

    pub(super) fn of(kind: &'a FormulaKind) -> Self {
        let inner = match kind {
            FormulaKind::True
            | FormulaKind::False
            | FormulaKind::Atom(_)
            | FormulaKind::Service(_) => OperandsInner::Slice([].iter()),
            FormulaKind::Not(c)
            | FormulaKind::Eventually { body: c, .. }
            | FormulaKind::Always { body: c, .. }
            | FormulaKind::Once { body: c, .. }
            | FormulaKind::Historically { body: c, .. } => {
                OperandsInner::Slice(std::slice::from_ref(c).iter())
            }
            FormulaKind::And(cs) | FormulaKind::Or(cs) => OperandsInner::Slice(cs.iter()),
            FormulaKind::Until { lhs, rhs, .. } | FormulaKind::Since { lhs, rhs, .. } => {
                OperandsInner::Pair([*lhs, *rhs].into_iter())
            }
        };
        Self { inner }
    }
}

impl Iterator for Operands<'_> {
    type Item = FormulaId;

    fn next(&mut self) -> Option<FormulaId> {
        match &mut self.inner {
            OperandsInner::Slice(it) => it.next().copied(),
            OperandsInner::Pair(it) => it.next(),
        }
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        match &self.inner {
            OperandsInner::Slice(it) => it.size_hint(),
            OperandsInner::Pair(it) => it.size_hint(),
        }
    }
}

impl DoubleEndedIterator for Operands<'_> {
    fn next_back(&mut self) -> Option<FormulaId> {
        match &mut self.inner {
            OperandsInner::Slice(it) => it.next_back().copied(),
            OperandsInner::Pair(it) => it.next_back(),
        }
    }
}

impl ExactSizeIterator for Operands<'_> {}

impl Formulas {
    /// Every node reachable from `roots`, each once, operands before the nodes that use them
    /// (the roots' operands in order, then the roots in order). Iterative. Ids outside the
    /// arena are skipped, and a (malformed) cycle is cut where it closes.
    pub fn post_order(&self, roots: &[FormulaId]) -> Vec<FormulaId> {
        let n = self.nodes().len();
        // 0 = unseen, 1 = entered (operands pending), 2 = emitted.
        let mut state = vec![0u8; n];
        let mut order = Vec::new();
        let mut stack: Vec<(FormulaId, bool)> = roots.iter().rev().map(|r| (*r, false)).collect();
        while let Some((id, expanded)) = stack.pop() {
            let Some(s) = state.get_mut(id.index()) else {
                continue;
            };
            if expanded {
                if *s == 1 {
                    *s = 2;
                    order.push(id);
                }
                continue;
            }
            if *s != 0 {
                continue;
            }
            *s = 1;
            stack.push((id, true));
            stack.extend(
                self.children(id)
                    .rev()
                    .filter(|c| state.get(c.index()) == Some(&0))
                    .map(|c| (c, false)),
            );
        }
        order
    }
}

/// Every key reachable from `roots` through `succ`, each once, successors before the keys that
/// reach them (iterative; a cycle is cut where it closes). `succ(k, out)` appends the
/// successors of `k` to `out` in order.
pub fn post_order_by<K, I>(roots: I, mut succ: impl FnMut(K, &mut Vec<K>)) -> Vec<K>
where
    K: Copy + Eq + Hash,
    I: IntoIterator<Item = K>,
{
    let mut entered: HashSet<K> = HashSet::new();
    let mut emitted: HashSet<K> = HashSet::new();
    let mut order = Vec::new();
    let mut buf = Vec::new();
    let mut roots: Vec<K> = roots.into_iter().collect();
    roots.reverse();
    let mut stack: Vec<(K, bool)> = roots.into_iter().map(|r| (r, false)).collect();
    while let Some((k, expanded)) = stack.pop() {
        if expanded {
            if emitted.insert(k) {
                order.push(k);
            }
            continue;
        }
        if !entered.insert(k) {
            continue;
        }
        stack.push((k, true));
        buf.clear();
        succ(k, &mut buf);
        stack.extend(
            buf.iter()
                .rev()
                .filter(|c| !entered.contains(*c))
                .map(|c| (*c, false)),
        );
    }
    order
}

/// A value per arena node, computed bottom-up by [`fold`]; `None` where not computed yet.
#[derive(Clone, Debug)]
pub struct Table<T> {
    values: Vec<Option<T>>,
}

impl<T> Default for Table<T> {
    fn default() -> Self {
        Self { values: Vec::new() }
    }
}

impl<T> Table<T> {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    /// The value of node `id`, if computed.
    pub fn get(&self, id: FormulaId) -> Option<&T> {
        self.values.get(id.index()).and_then(Option::as_ref)
    }
}

/// Computes `step(id, operand values)` for every node reachable from `roots` that `table` does
/// not hold yet, operands first, and stores the results in `table`. `step` receives the values
/// of the node's operands in the order of [`Formulas::children`] (an operand on a cycle, or
/// outside the arena, is missing from that list, so a malformed arena cannot make it fail).
pub fn fold<T>(
    formulas: &Formulas,
    roots: &[FormulaId],
    table: &mut Table<T>,
    mut step: impl FnMut(FormulaId, &FormulaKind, &[&T]) -> T,
) {
    let n = formulas.nodes().len();
    if table.values.len() < n {
        table.values.resize_with(n, || None);
    }
    let pending: Vec<FormulaId> = roots
        .iter()
        .copied()
        .filter(|r| table.get(*r).is_none())
        .collect();
    if pending.is_empty() {
        return;
    }
    // Nodes already in the table are not re-entered: their subgraphs were folded before.
    let order = post_order_by(pending, |id: FormulaId, out| {
        out.extend(
            formulas
                .children(id)
                .filter(|c| c.index() < n && table.values[c.index()].is_none()),
        );
    });
    for id in order {
        if id.index() >= n {
            continue;
        }
        let value = {
            let operands: Vec<&T> = formulas.children(id).filter_map(|c| table.get(c)).collect();
            step(id, formulas.kind(id), &operands)
        };
        table.values[id.index()] = Some(value);
    }
}

/// The depth and the expanded size of a formula.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Measure {
    /// Nodes on the longest root-to-leaf path (a leaf has depth 1); saturates at `u32::MAX`.
    pub depth: u32,
    /// Nodes of the formula written out as a tree, every shared subformula counted at each
    /// use; saturates at `u64::MAX`.
    pub size: u64,
}

/// The [`Measure`] of `root`, extending `table` (pass the same table for formulas of one arena
/// so shared nodes are measured once).
pub fn measure(formulas: &Formulas, root: FormulaId, table: &mut Table<Measure>) -> Measure {
    fold(formulas, &[root], table, |_, _, ops| Measure {
        depth: ops
            .iter()
            .map(|m| m.depth)
            .max()
            .unwrap_or(0)
            .saturating_add(1),
        size: ops.iter().fold(1u64, |acc, m| acc.saturating_add(m.size)),
    });
    table.get(root).copied().unwrap_or(Measure {
        depth: u32::MAX,
        size: u64::MAX,
    })
}

/// What a [`Demand`] frame does next.
#[derive(Clone, Debug, PartialEq)]
pub enum Step<K, V> {
    /// It needs the value of this key; the driver resumes the frame with it.
    Need(K),
    /// It is finished with this value.
    Done(V),
}

/// A memoised evaluation whose computations ask for operand values one at a time (see
/// [`demand`]). The evaluation state lives in the implementor (memo tables, output being
/// built), each pending computation in a `Frame`.
pub trait Demand {
    /// What is evaluated, e.g. (node, time index).
    type Key: Copy;
    /// Its value.
    type Value: Clone;
    /// A computation in progress.
    type Frame;
    /// Why an evaluation fails.
    type Error;

    /// The value of `key` when it is known without a computation (a memo hit, a constant).
    fn ready(&mut self, key: Self::Key) -> Result<Option<Self::Value>, Self::Error>;

    /// A computation of `key`, before it has received anything.
    fn start(&mut self, key: Self::Key) -> Result<Self::Frame, Self::Error>;

    /// Advances `frame`: `input` is the value of the key the frame asked for last (`None` on
    /// the first call).
    fn resume(
        &mut self,
        frame: &mut Self::Frame,
        input: Option<Self::Value>,
    ) -> Result<Step<Self::Key, Self::Value>, Self::Error>;

    /// Records the value of a finished computation (typically in a memo table).
    fn finish(&mut self, key: Self::Key, value: &Self::Value);
}

/// Evaluates `root` with an explicit stack of frames: a frame that needs a key either gets it
/// from [`Demand::ready`] at once or waits while a new frame computes it. The machine stack use
/// is constant whatever the nesting depth; memoisation is the implementor's ([`Demand::ready`]
/// after [`Demand::finish`]). A frame must not (transitively) need its own key.
pub fn demand<D: Demand>(d: &mut D, root: D::Key) -> Result<D::Value, D::Error> {
    if let Some(v) = d.ready(root)? {
        return Ok(v);
    }
    let mut root_frame = d.start(root)?;
    // Frames above the root's, innermost last.
    let mut stack: Vec<(D::Key, D::Frame)> = Vec::new();
    let mut input: Option<D::Value> = None;
    loop {
        let (key, frame) = match stack.last_mut() {
            Some((k, f)) => (*k, f),
            None => (root, &mut root_frame),
        };
        match d.resume(frame, input.take())? {
            Step::Done(v) => {
                d.finish(key, &v);
                if stack.pop().is_none() {
                    return Ok(v);
                }
                input = Some(v);
            }
            Step::Need(k) => match d.ready(k)? {
                Some(v) => input = Some(v),
                None => {
                    let f = d.start(k)?;
                    stack.push((k, f));
                }
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diag::Span;
    use crate::ir::{AtomKind, Cmp, Interval, Origin, SignalId, SignalRef};

    fn atom(f: &mut Formulas) -> FormulaId {
        let a = f.add_atom(
            AtomKind::Linear {
                terms: vec![(SignalRef::Plain(SignalId(0)), 1.0)],
                cmp: Cmp::Gt,
                rhs: 0.0,
            },
            Span::default(),
        );
        f.add(FormulaKind::Atom(a), Span::default(), Origin::Direct)
    }

    fn add(f: &mut Formulas, kind: FormulaKind) -> FormulaId {
        f.add(kind, Span::default(), Origin::Direct)
    }

    /// f_i = F[0,1] f_{i-1} | G[0,1] f_{i-1}: a DAG of 3n + 1 nodes, a tree of ~2^(n+1).
    fn doubling(f: &mut Formulas, n: usize) -> FormulaId {
        let mut id = atom(f);
        for _ in 0..n {
            let a = add(
                f,
                FormulaKind::Eventually {
                    interval: Interval::bounded(0, 1),
                    body: id,
                },
            );
            let b = add(
                f,
                FormulaKind::Always {
                    interval: Interval::bounded(0, 1),
                    body: id,
                },
            );
            id = add(f, FormulaKind::Or(vec![a, b]));
        }
        id
    }

    #[test]
    fn post_order_visits_shared_nodes_once_operands_first() {
        let mut f = Formulas::new();
        let root = doubling(&mut f, 40);
        let order = f.post_order(&[root]);
        assert_eq!(order.len(), f.nodes().len());
        let mut seen = vec![false; f.nodes().len()];
        for id in &order {
            assert!(
                f.children(*id).all(|c| seen[c.index()]),
                "operand after {id:?}"
            );
            seen[id.index()] = true;
        }
        assert_eq!(order.last(), Some(&root));
    }

    #[test]
    fn deep_chains_need_no_machine_stack() {
        let mut f = Formulas::new();
        let mut id = atom(&mut f);
        for _ in 0..300_000 {
            id = add(&mut f, FormulaKind::Not(id));
        }
        let mut t = Table::new();
        let m = std::thread::Builder::new()
            .stack_size(64 * 1024)
            .spawn(move || (f.post_order(&[id]).len(), measure(&f, id, &mut t)))
            .unwrap()
            .join()
            .unwrap();
        assert_eq!(m.0, 300_001);
        assert_eq!(
            m.1,
            Measure {
                depth: 300_001,
                size: 300_001
            }
        );
    }

    #[test]
    fn measure_counts_the_tree_and_saturates() {
        let mut f = Formulas::new();
        let small = doubling(&mut f, 3);
        let mut t = Table::new();
        // size(n) = 2 size(n-1) + 3, size(0) = 1.
        assert_eq!(measure(&f, small, &mut t), Measure { depth: 7, size: 29 });
        let big = doubling(&mut f, 80);
        let m = measure(&f, big, &mut t);
        assert_eq!((m.depth, m.size), (161, u64::MAX));
    }

    #[test]
    fn fold_extends_its_table_without_recomputing() {
        let mut f = Formulas::new();
        let p = atom(&mut f);
        let q = add(&mut f, FormulaKind::Not(p));
        let mut t = Table::new();
        let mut calls = 0;
        fold(&f, &[q], &mut t, |_, _, ops: &[&u32]| {
            calls += 1;
            ops.iter().copied().sum::<u32>() + 1
        });
        let r = add(&mut f, FormulaKind::And(vec![q, p]));
        fold(&f, &[r], &mut t, |_, _, ops: &[&u32]| {
            calls += 1;
            ops.iter().copied().sum::<u32>() + 1
        });
        assert_eq!(calls, 3);
        assert_eq!(t.get(r), Some(&4));
    }

    #[test]
    fn post_order_by_cuts_cycles() {
        let order = post_order_by([0u32], |k, out| out.push((k + 1) % 4));
        assert_eq!(order, [3, 2, 1, 0]);
    }

    /// Counts the paths of a DAG by demand: frames ask for one operand at a time.
    struct Paths<'a> {
        f: &'a Formulas,
        memo: std::collections::HashMap<FormulaId, u64>,
        starts: usize,
    }

    impl Demand for Paths<'_> {
        type Key = FormulaId;
        type Value = u64;
        type Frame = (Vec<FormulaId>, u64);
        type Error = ();

        fn ready(&mut self, key: FormulaId) -> Result<Option<u64>, ()> {
            Ok(self.memo.get(&key).copied())
        }

        fn start(&mut self, key: FormulaId) -> Result<Self::Frame, ()> {
            self.starts += 1;
            Ok((self.f.children(key).rev().collect(), 0))
        }

        fn resume(
            &mut self,
            (todo, acc): &mut Self::Frame,
            input: Option<u64>,
        ) -> Result<Step<FormulaId, u64>, ()> {
            if let Some(v) = input {
                *acc = acc.saturating_add(v);
            }
            Ok(match todo.pop() {
                Some(c) => Step::Need(c),
                None => Step::Done((*acc).max(1)),
            })
        }

        fn finish(&mut self, key: FormulaId, value: &u64) {
            self.memo.insert(key, *value);
        }
    }

    #[test]
    fn demand_is_memoised_and_stack_free() {
        let mut f = Formulas::new();
        let root = doubling(&mut f, 30);
        let mut d = Paths {
            f: &f,
            memo: Default::default(),
            starts: 0,
        };
        assert_eq!(demand(&mut d, root), Ok(1 << 30));
        assert_eq!(d.starts, f.nodes().len());
        let mut g = Formulas::new();
        let mut id = atom(&mut g);
        for _ in 0..200_000 {
            id = add(&mut g, FormulaKind::Not(id));
        }
        let v = std::thread::Builder::new()
            .stack_size(64 * 1024)
            .spawn(move || {
                let mut d = Paths {
                    f: &g,
                    memo: Default::default(),
                    starts: 0,
                };
                demand(&mut d, id)
            })
            .unwrap()
            .join()
            .unwrap();
        assert_eq!(v, Ok(1));
    }
}
