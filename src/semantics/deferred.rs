//! Liveness obligations that a finite trace satisfies only weakly because their window reaches
//! past the trace's end: what a plan over ℓ..ℓ+N "satisfies" by doing nothing.
//!
//! Consumes: a formula, the regions and a trace y⁰…y^H. Produces: the [`Deferred`] obligations:
//! each an `F` (or a `U`, or a `!G`) whose verdict at its step is undetermined and whose window
//! is unbounded or ends past H, reached from the root at index 0 through sub-formulas that are
//! themselves undetermined (through a past operator: its latest undetermined operand index). Inside a `G` only the window's first step is followed, so a
//! recurrence such as `G F[0, 6] p` counts only when its first obligation is deferred, not the
//! later ones every receding-horizon plan leaves to the next solve.

use std::collections::HashMap;

use super::atoms::Samples;
use super::eval::{Evaluator, Signal, Verdict};
use crate::diag::Diagnostic;
use crate::ir::{Bound, FormulaId, FormulaKind, Formulas, Interval, Region, walk};

/// One obligation met only beyond the trace's end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Deferred {
    /// The `F`, `U` or `G` node (a `G` under a negation).
    pub node: FormulaId,
    /// Whether the obligation is the node's negation (`!G φ`, which is `F !φ`).
    pub negated: bool,
    /// The index at which the obligation is evaluated.
    pub step: usize,
    /// Its window in absolute indices, `[step + lo, step + hi]`, `None` for an unbounded end.
    pub window: (u64, Option<u64>),
}

/// The indices `[max(j − hi, 0), j − lo]` of a past window at `j` (empty when `j < lo`).
fn past_window(j: usize, i: &Interval) -> (usize, usize) {
    let Some(top) = j.checked_sub(i.lo as usize) else {
        return (1, 0);
    };
    let bottom = match i.hi {
        Bound::Finite(h) => j.saturating_sub(h as usize),
        Bound::Unbounded => 0,
    };
    (bottom, top)
}

/// The obligations of `root` that the trace `samples` (H + 1 samples) satisfies only because they
/// reach past index H, in the order of a depth-first walk from the root at index 0. Empty when
/// the root is satisfied or violated at index 0.
pub fn deferred(
    formulas: &Formulas,
    regions: &[Region],
    samples: &Samples,
    root: FormulaId,
) -> Result<Vec<Deferred>, Diagnostic> {
    let Some(last) = samples.len().checked_sub(1) else {
        return Ok(Vec::new());
    };
    let eval = Evaluator::new(formulas, regions, samples);
    let mut verdicts: HashMap<FormulaId, Signal<Verdict>> = HashMap::new();
    let mut error = None;
    let mut verdict = |f: FormulaId, j: usize| -> Option<Verdict> {
        if let Some(s) = verdicts.get(&f) {
            return Some(s.at(j));
        }
        match eval.verdicts(f) {
            Ok(s) => {
                let v = s.at(j);
                verdicts.insert(f, s);
                Some(v)
            }
            Err(d) => {
                error.get_or_insert(d);
                None
            }
        }
    };
    let mut found = Vec::new();
    // Keys: (node, index, polarity); a key's successors are the undetermined operands that
    // explain its own undetermined verdict.
    walk::post_order_by([(root, 0usize, true)], |(f, j, positive), out| {
        if verdict(f, j) != Some(Verdict::Undetermined) {
            return;
        }
        let mut pending = |g: FormulaId, k: usize| verdict(g, k) == Some(Verdict::Undetermined);
        let window = |i: &Interval| {
            let lo = j as u64 + u64::from(i.lo);
            let hi = match i.hi {
                Bound::Finite(h) => Some(j as u64 + u64::from(h)),
                Bound::Unbounded => None,
            };
            (lo, hi)
        };
        let past_end = |w: (u64, Option<u64>)| w.1.is_none_or(|hi| hi > last as u64);
        match formulas.kind(f) {
            FormulaKind::True
            | FormulaKind::False
            | FormulaKind::Atom(_)
            | FormulaKind::Service(_) => {}
            FormulaKind::Not(g) => out.push((*g, j, !positive)),
            FormulaKind::And(xs) | FormulaKind::Or(xs) => {
                out.extend(
                    xs.iter()
                        .filter(|x| pending(**x, j))
                        .map(|x| (*x, j, positive)),
                );
            }
            FormulaKind::Eventually { interval, body } | FormulaKind::Always { interval, body } => {
                let eventually = matches!(formulas.kind(f), FormulaKind::Eventually { .. });
                let w = window(interval);
                if eventually == positive {
                    if past_end(w) {
                        found.push(Deferred {
                            node: f,
                            negated: !positive,
                            step: j,
                            window: w,
                        });
                        return;
                    }
                    let (lo, hi) = (w.0 as usize, w.1.map_or(last, |h| h as usize));
                    if let Some(k) = (lo..=hi.min(last)).find(|&k| pending(*body, k)) {
                        out.push((*body, k, positive));
                    }
                } else {
                    let first = w.0 as usize;
                    if first <= last && pending(*body, first) {
                        out.push((*body, first, positive));
                    }
                }
            }
            FormulaKind::Once { interval, body } | FormulaKind::Historically { interval, body } => {
                let (lo, hi) = past_window(j, interval);
                if let Some(k) = (lo..=hi).rev().find(|&k| pending(*body, k)) {
                    out.push((*body, k, positive));
                }
            }
            FormulaKind::Since { lhs, rhs, interval } => {
                if pending(*lhs, j) {
                    out.push((*lhs, j, positive));
                } else {
                    let (lo, hi) = past_window(j, interval);
                    if let Some(k) = (lo..=hi).rev().find(|&k| pending(*rhs, k)) {
                        out.push((*rhs, k, positive));
                    }
                }
            }
            FormulaKind::Until { interval, .. } => {
                let w = window(interval);
                if positive && past_end(w) {
                    found.push(Deferred {
                        node: f,
                        negated: false,
                        step: j,
                        window: w,
                    });
                }
            }
        }
    });
    match error {
        Some(d) => Err(d),
        None => Ok(found),
    }
}
