//! Necessary length L(φ) of every spec (Section II-E of the paper, after Maler and Nickovic).
//!
//! Consumes: the formula arena and the specs of an [`ir::Mission`]. Produces: a
//! [`HorizonTable`] with one row per spec, in spec order.
//!
//! L(π) = L(⊤) = L(⊥) = 0, L(¬φ) = L(φ), L(φ₁ ∧ φ₂) = L(φ₁ ∨ φ₂) = max(L(φ₁), L(φ₂)),
//! L(φ₁ U\[j₁,j₂\] φ₂) = max(L(φ₁), L(φ₂)) + j₂; `F` and `G` are `⊤ U` and `¬F¬`, so they add
//! their upper bound to the length of their body. An operator without upper bound, and an
//! unexpanded `service` (which stands for `G …`), make the length unbounded. The past operators
//! read their operands at or before the current index: L(O_[a,b] φ) = L(H_[a,b] φ) =
//! max(L(φ) − a, 0) and L(φ₁ S_[a,b] φ₂) = max(L(φ₁), L(φ₂) − a), whatever b (also unbounded). Lengths are exact
//! (`u64`: a sum of at most [`crate::lower::MAX_FORMULA_DEPTH`] interval ends of `u32` each), so
//! a formula longer than any trace is reported with its true length, never a saturated one.

use crate::ir::walk::{self, Table};
use crate::ir::{self, Bound, FormulaId, FormulaKind, Formulas};

/// The necessary length of a formula, in steps.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Horizon {
    /// A trajectory of `n + 1` samples (indices 0..=n) decides the formula.
    Finite(u64),
    /// No finite prefix is enough (an unbounded temporal operator).
    Unbounded,
}

impl Horizon {
    /// max(self, other), where `Unbounded` is the largest.
    pub fn max(self, other: Horizon) -> Horizon {
        match (self, other) {
            (Horizon::Finite(a), Horizon::Finite(b)) => Horizon::Finite(a.max(b)),
            _ => Horizon::Unbounded,
        }
    }

    /// self + the upper bound of a window (an unbounded window gives `Unbounded`).
    pub fn plus(self, hi: Bound) -> Horizon {
        match (self, hi) {
            (Horizon::Finite(a), Bound::Finite(b)) => a
                .checked_add(u64::from(b))
                .map_or(Horizon::Unbounded, Horizon::Finite),
            _ => Horizon::Unbounded,
        }
    }

    /// self − `lo` (at least 0): an operand read `lo` or more steps in the past needs `lo` fewer
    /// samples after the current index.
    pub fn minus(self, lo: u32) -> Horizon {
        match self {
            Horizon::Finite(a) => Horizon::Finite(a.saturating_sub(u64::from(lo))),
            Horizon::Unbounded => Horizon::Unbounded,
        }
    }

    /// Whether the length is finite.
    pub fn is_finite(self) -> bool {
        matches!(self, Horizon::Finite(_))
    }
}

/// The necessary length of one spec.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct HorizonRow {
    /// Spec name.
    pub spec: String,
    /// Root formula of the spec.
    pub root: FormulaId,
    /// L(φ) in steps.
    pub steps: Horizon,
    /// L(φ)·T_s in seconds, when finite and T_s is known.
    pub seconds: Option<f64>,
}

/// One row per spec, in spec order.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct HorizonTable {
    /// The rows.
    pub rows: Vec<HorizonRow>,
}

impl HorizonTable {
    /// The row of spec `name`.
    pub fn get(&self, name: &str) -> Option<&HorizonRow> {
        self.rows.iter().find(|r| r.spec == name)
    }
}

/// L(φ) of the formula rooted at `root` (shared sub-formulas are evaluated once).
pub fn necessary_length(formulas: &Formulas, root: FormulaId) -> Horizon {
    let mut table = Table::new();
    walk::fold(formulas, &[root], &mut table, |_, kind, ops| {
        let max_operands = ops.iter().fold(Horizon::Finite(0), |acc, h| acc.max(**h));
        match kind {
            FormulaKind::True | FormulaKind::False | FormulaKind::Atom(_) => Horizon::Finite(0),
            FormulaKind::Service(_) => Horizon::Unbounded,
            FormulaKind::Not(_) | FormulaKind::And(_) | FormulaKind::Or(_) => max_operands,
            FormulaKind::Until { interval, .. }
            | FormulaKind::Eventually { interval, .. }
            | FormulaKind::Always { interval, .. } => max_operands.plus(interval.hi),
            FormulaKind::Once { interval, .. } | FormulaKind::Historically { interval, .. } => ops
                .first()
                .map_or(Horizon::Finite(0), |h| h.minus(interval.lo)),
            FormulaKind::Since { interval, .. } => match ops {
                [lhs, rhs] => lhs.max(rhs.minus(interval.lo)),
                _ => max_operands,
            },
        }
    });
    table.get(root).copied().unwrap_or(Horizon::Unbounded)
}

/// The necessary length of every spec of the mission.
pub fn horizons(mission: &ir::Mission) -> HorizonTable {
    let ts = mission
        .params
        .ts
        .as_ref()
        .map(|t| t.value)
        .filter(|t| t.is_finite() && *t > 0.0);
    let rows = mission
        .specs
        .iter()
        .map(|spec| {
            let steps = necessary_length(&mission.formulas, spec.root);
            let seconds = match (steps, ts) {
                (Horizon::Finite(n), Some(ts)) => Some(n as f64 * ts),
                _ => None,
            };
            HorizonRow {
                spec: spec.name.value.clone(),
                root: spec.root,
                steps,
                seconds,
            }
        })
        .collect();
    HorizonTable { rows }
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
                cmp: Cmp::Le,
                rhs: 1.0,
            },
            Span::default(),
        );
        f.add(FormulaKind::Atom(a), Span::default(), Origin::Direct)
    }

    fn add(f: &mut Formulas, kind: FormulaKind) -> FormulaId {
        f.add(kind, Span::default(), Origin::Direct)
    }

    #[test]
    fn atoms_and_constants_have_length_zero() {
        let mut f = Formulas::new();
        let p = atom(&mut f);
        let t = add(&mut f, FormulaKind::True);
        let n = add(&mut f, FormulaKind::Not(p));
        let and = add(&mut f, FormulaKind::And(vec![n, t]));
        assert_eq!(necessary_length(&f, and), Horizon::Finite(0));
    }

    #[test]
    fn until_adds_upper_bound_to_max_of_operands() {
        let mut f = Formulas::new();
        let p = atom(&mut f);
        let q = atom(&mut f);
        let fp = add(
            &mut f,
            FormulaKind::Eventually {
                interval: Interval::bounded(2, 7),
                body: p,
            },
        );
        let gq = add(
            &mut f,
            FormulaKind::Always {
                interval: Interval::bounded(0, 3),
                body: q,
            },
        );
        let u = add(
            &mut f,
            FormulaKind::Until {
                lhs: fp,
                rhs: gq,
                interval: Interval::bounded(1, 5),
            },
        );
        // max(7, 3) + 5
        assert_eq!(necessary_length(&f, u), Horizon::Finite(12));
        let or = add(&mut f, FormulaKind::Or(vec![gq, u]));
        assert_eq!(necessary_length(&f, or), Horizon::Finite(12));
    }

    #[test]
    fn paper_scenario_two_negated_eventually_always() {
        // ¬F[0,20] G[0,2] p has length 22; wrapping in G makes it unbounded.
        let mut f = Formulas::new();
        let p = atom(&mut f);
        let g = add(
            &mut f,
            FormulaKind::Always {
                interval: Interval::bounded(0, 2),
                body: p,
            },
        );
        let fg = add(
            &mut f,
            FormulaKind::Eventually {
                interval: Interval::bounded(0, 20),
                body: g,
            },
        );
        let not = add(&mut f, FormulaKind::Not(fg));
        assert_eq!(necessary_length(&f, not), Horizon::Finite(22));
        let outer = add(
            &mut f,
            FormulaKind::Always {
                interval: Interval::unbounded(0),
                body: not,
            },
        );
        assert_eq!(necessary_length(&f, outer), Horizon::Unbounded);
    }

    #[test]
    fn service_is_unbounded_and_sums_are_exact() {
        let mut f = Formulas::new();
        let s = add(&mut f, FormulaKind::Service(ir::ServiceForm::Strict));
        assert_eq!(necessary_length(&f, s), Horizon::Unbounded);
        let p = atom(&mut f);
        let a = add(
            &mut f,
            FormulaKind::Eventually {
                interval: Interval::bounded(0, u32::MAX - 1),
                body: p,
            },
        );
        let b = add(
            &mut f,
            FormulaKind::Eventually {
                interval: Interval::bounded(0, 10),
                body: a,
            },
        );
        assert_eq!(
            necessary_length(&f, b),
            Horizon::Finite(u64::from(u32::MAX) + 9),
            "no saturation at u32::MAX"
        );
    }

    #[test]
    fn past_operators_need_no_later_samples() {
        let mut f = Formulas::new();
        let p = atom(&mut f);
        let fp = add(
            &mut f,
            FormulaKind::Eventually {
                interval: Interval::bounded(0, 7),
                body: p,
            },
        );
        let once = add(
            &mut f,
            FormulaKind::Once {
                interval: Interval::bounded(2, 30),
                body: fp,
            },
        );
        assert_eq!(necessary_length(&f, once), Horizon::Finite(5), "7 − 2");
        let hist = add(
            &mut f,
            FormulaKind::Historically {
                interval: Interval::unbounded(9),
                body: fp,
            },
        );
        assert_eq!(necessary_length(&f, hist), Horizon::Finite(0));
        let since = add(
            &mut f,
            FormulaKind::Since {
                lhs: p,
                rhs: fp,
                interval: Interval::bounded(3, 4),
            },
        );
        assert_eq!(necessary_length(&f, since), Horizon::Finite(4));
        let since = add(
            &mut f,
            FormulaKind::Since {
                lhs: fp,
                rhs: p,
                interval: Interval::unbounded(3),
            },
        );
        assert_eq!(necessary_length(&f, since), Horizon::Finite(7));
    }

    #[test]
    fn deep_nesting_does_not_overflow_the_stack() {
        let mut f = Formulas::new();
        let mut id = atom(&mut f);
        for _ in 0..200_000 {
            id = add(&mut f, FormulaKind::Not(id));
        }
        id = add(
            &mut f,
            FormulaKind::Eventually {
                interval: Interval::bounded(0, 4),
                body: id,
            },
        );
        assert_eq!(necessary_length(&f, id), Horizon::Finite(4));
    }
}
