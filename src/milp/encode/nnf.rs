//! Negation normal form of a spec.
//!
//! Consumes: a formula of the IR arena. Produces: a local arena in which negation only sits on
//! atoms (as a polarity), `¬(φ U ψ)` became a release, `¬F` a `G` and `¬G` an `F`; nodes are
//! shared by (formula, polarity); `¬O` became `H¬`, `¬H` `O¬`, and `¬(φ S ψ)` the dual since
//! (`ext` indices past the trace, a past operator still reads it). Each node also carries its
//! *tail* value: its truth value at any index beyond the trace plus its `ext`, where every
//! literal is true in the weak view (the default) and false in the strong one — a constant
//! unless an unbounded past operator makes it a literal of the trace.

use std::collections::HashMap;

use super::bug;
use crate::diag::Diagnostic;
use crate::ir::{AtomId, FormulaId, FormulaKind, Formulas, Interval, walk};

/// The shape of a node in negation normal form.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum NKind {
    /// ⊤ or ⊥.
    Const(bool),
    /// An atom, negated when `neg`.
    Lit { atom: AtomId, neg: bool },
    /// Conjunction.
    And(Vec<usize>),
    /// Disjunction.
    Or(Vec<usize>),
    /// F_I body.
    Ev { iv: Interval, body: usize },
    /// G_I body.
    Al { iv: Interval, body: usize },
    /// lhs U_I rhs.
    Until {
        lhs: usize,
        rhs: usize,
        iv: Interval,
    },
    /// lhs R_I rhs ≡ ¬(¬lhs U_I ¬rhs): every index of the window satisfies rhs or is preceded
    /// in the window's prefix by an index satisfying lhs.
    Release {
        lhs: usize,
        rhs: usize,
        iv: Interval,
    },
    /// O_I body (`H_I` when `all`): body at some (every) index of j − I that is ≥ 0.
    Past {
        iv: Interval,
        body: usize,
        all: bool,
    },
    /// lhs S_I rhs, or when `dual` its negation's form ¬(¬lhs S_I ¬rhs): every index j′ of the
    /// window satisfies rhs or is followed in (j′, j] by an index satisfying lhs.
    Since {
        lhs: usize,
        rhs: usize,
        iv: Interval,
        dual: bool,
    },
}

/// A node with the IR formula it came from.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct NNode {
    pub(crate) kind: NKind,
    pub(crate) src: FormulaId,
    pub(crate) neg: bool,
    /// The node's value at every index past the trace's last h + [`NNode::ext`], when it is a
    /// constant (`None` when an unbounded past operator makes it a literal of the trace).
    pub(crate) tail: Option<bool>,
    /// [`crate::ir::past_extension`]: past index h + ext + 1 the literal no longer changes.
    pub(crate) ext: usize,
}

impl NNode {
    /// A readable unique tag, `n12` or `n12n` for the negated polarity.
    pub(crate) fn tag(&self) -> String {
        format!("n{}{}", self.src.0, if self.neg { "n" } else { "" })
    }
}

/// The arena.
#[derive(Clone, Debug)]
pub(crate) struct Nnf {
    pub(crate) nodes: Vec<NNode>,
    memo: HashMap<(FormulaId, bool), usize>,
    /// The value of every literal beyond the trace: true (weak view) or false (strong).
    lit_tail: bool,
}

impl Nnf {
    /// An empty arena whose literals beyond the trace are `lit_tail`.
    pub(crate) fn new(lit_tail: bool) -> Self {
        Self {
            nodes: Vec::new(),
            memo: HashMap::new(),
            lit_tail,
        }
    }

    /// Converts the formula `root` (negated when `neg`) and returns its node. The pairs
    /// (formula, polarity) reachable from the root are visited once each, in post-order
    /// ([`walk::post_order_by`]), so depth and sharing cost no stack and no re-expansion.
    pub(crate) fn build(
        &mut self,
        f: &Formulas,
        root: FormulaId,
        neg: bool,
    ) -> Result<usize, Diagnostic> {
        let order = walk::post_order_by([(root, neg)], |(id, neg), out| {
            if self.memo.contains_key(&(id, neg)) {
                return;
            }
            let flip = matches!(f.kind(id), FormulaKind::Not(_));
            out.extend(f.children(id).map(|c| (c, neg != flip)));
        });
        for (id, neg) in order {
            if self.memo.contains_key(&(id, neg)) {
                continue;
            }
            let n = self.convert(f, id, neg)?;
            self.memo.insert((id, neg), n);
        }
        self.get(root, neg)
    }

    fn get(&self, id: FormulaId, neg: bool) -> Result<usize, Diagnostic> {
        self.memo
            .get(&(id, neg))
            .copied()
            .ok_or_else(|| bug(format!("formula node {} converted out of order", id.0)))
    }

    /// The node of (`id`, `neg`), its operands already converted.
    fn convert(&mut self, f: &Formulas, id: FormulaId, neg: bool) -> Result<usize, Diagnostic> {
        let kind = match f.kind(id) {
            FormulaKind::True => NKind::Const(!neg),
            FormulaKind::False => NKind::Const(neg),
            FormulaKind::Atom(a) => NKind::Lit { atom: *a, neg },
            FormulaKind::Not(c) => return self.get(*c, !neg),
            FormulaKind::And(cs) | FormulaKind::Or(cs) => {
                let kids = cs
                    .iter()
                    .map(|c| self.get(*c, neg))
                    .collect::<Result<Vec<_>, _>>()?;
                if matches!(f.kind(id), FormulaKind::And(_)) != neg {
                    NKind::And(kids)
                } else {
                    NKind::Or(kids)
                }
            }
            FormulaKind::Eventually { interval, body } => {
                let body = self.get(*body, neg)?;
                if neg {
                    NKind::Al {
                        iv: *interval,
                        body,
                    }
                } else {
                    NKind::Ev {
                        iv: *interval,
                        body,
                    }
                }
            }
            FormulaKind::Always { interval, body } => {
                let body = self.get(*body, neg)?;
                if neg {
                    NKind::Ev {
                        iv: *interval,
                        body,
                    }
                } else {
                    NKind::Al {
                        iv: *interval,
                        body,
                    }
                }
            }
            FormulaKind::Until { lhs, rhs, interval } => {
                let (lhs, rhs) = (self.get(*lhs, neg)?, self.get(*rhs, neg)?);
                if neg {
                    NKind::Release {
                        lhs,
                        rhs,
                        iv: *interval,
                    }
                } else {
                    NKind::Until {
                        lhs,
                        rhs,
                        iv: *interval,
                    }
                }
            }
            FormulaKind::Once { interval, body } | FormulaKind::Historically { interval, body } => {
                let once = matches!(f.kind(id), FormulaKind::Once { .. });
                NKind::Past {
                    iv: *interval,
                    body: self.get(*body, neg)?,
                    all: once == neg,
                }
            }
            FormulaKind::Since { lhs, rhs, interval } => NKind::Since {
                lhs: self.get(*lhs, neg)?,
                rhs: self.get(*rhs, neg)?,
                iv: *interval,
                dual: neg,
            },
            FormulaKind::Service(_) => {
                return Err(bug(format!(
                    "formula node {} is an unexpanded `service`",
                    id.0
                )));
            }
        };
        let tail = self.tail(&kind);
        let ops: Vec<u64> = f
            .children(id)
            .filter_map(|c| self.memo.get(&(c, neg)))
            .map(|n| self.nodes[*n].ext as u64)
            .collect();
        let ext = usize::try_from(crate::ir::past_extension(f.kind(id), &ops))
            .map_err(|_| bug(format!("past reach of formula node {} out of range", id.0)))?;
        self.nodes.push(NNode {
            kind,
            src: id,
            neg,
            tail,
            ext,
        });
        Ok(self.nodes.len() - 1)
    }

    /// An upper bound on the (node, index) literal expansions of encoding a trace whose last
    /// index is `h`: every node at each index 0..=h reads its operands, a window at most h + 2
    /// of them (indices past h share one value), an until both operands over its prefix and
    /// window. Saturating.
    pub(crate) fn work(&self, h: usize) -> u64 {
        let indices = (h as u64).saturating_add(1);
        let width = |iv: &Interval| -> u64 {
            let w = match iv.hi {
                crate::ir::Bound::Finite(b) => u64::from(b - iv.lo.min(b)) + 1,
                crate::ir::Bound::Unbounded => u64::MAX,
            };
            w.min(indices.saturating_add(1))
        };
        self.nodes
            .iter()
            .map(|n| match &n.kind {
                NKind::Const(_) | NKind::Lit { .. } => 1,
                NKind::And(cs) | NKind::Or(cs) => cs.len() as u64,
                NKind::Ev { iv, .. } | NKind::Al { iv, .. } => width(iv),
                NKind::Past { .. } | NKind::Since { .. } => {
                    // Both operands over at most every index of the trace and past it.
                    (indices + n.ext as u64 + 2).saturating_mul(2)
                }
                NKind::Until { iv, .. } | NKind::Release { iv, .. } => {
                    // Both operands over the prefix [j, j + lo) and the window.
                    width(&Interval::bounded(
                        0,
                        match iv.hi {
                            crate::ir::Bound::Finite(b) => b,
                            crate::ir::Bound::Unbounded => u32::MAX,
                        },
                    ))
                    .saturating_mul(2)
                }
            })
            .zip(self.nodes.iter())
            .fold(0u64, |acc, (per, n)| {
                // A node a past operator extends is also expanded at h + 1 ..= h + 1 + ext.
                let at = if n.ext == 0 {
                    indices
                } else {
                    indices.saturating_add(n.ext as u64 + 1)
                };
                acc.saturating_add(per.saturating_mul(at))
            })
    }

    /// The value of a node at every index far enough beyond the trace, if it is a constant.
    fn tail(&self, kind: &NKind) -> Option<bool> {
        let t = |n: &usize| self.nodes[*n].tail;
        let all = |cs: &[usize]| cs.iter().map(t).collect::<Option<Vec<bool>>>();
        Some(match kind {
            NKind::Const(b) => *b,
            NKind::Lit { .. } => self.lit_tail,
            NKind::And(cs) => all(cs)?.into_iter().all(|b| b),
            NKind::Or(cs) => all(cs)?.into_iter().any(|b| b),
            NKind::Ev { body, .. } | NKind::Al { body, .. } => t(body)?,
            NKind::Until { lhs, rhs, iv } => t(rhs)? && (iv.lo == 0 || t(lhs)?),
            NKind::Release { lhs, rhs, iv } => t(rhs)? || (iv.lo > 0 && t(lhs)?),
            NKind::Past { iv, body, .. } => match iv.hi {
                crate::ir::Bound::Finite(_) => t(body)?,
                crate::ir::Bound::Unbounded => return None,
            },
            NKind::Since { lhs, rhs, iv, dual } => match iv.hi {
                crate::ir::Bound::Finite(_) if *dual => t(rhs)? || (iv.lo > 0 && t(lhs)?),
                crate::ir::Bound::Finite(_) => t(rhs)? && (iv.lo == 0 || t(lhs)?),
                crate::ir::Bound::Unbounded => return None,
            },
        })
    }
}
