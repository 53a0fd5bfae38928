//! Conflict analysis: rows over binaries learnt from the dual proofs of pruned nodes.
//!
//! Consumes: the [`Proof`] of a node relaxation that was infeasible or above the cutoff, the
//! node's bounds and the root bounds. Produces: a [`ConflictPool`] of short linear rows over
//! binaries, each valid for every point of the model (better than the cutoff of its proof), that
//! the search propagates at every later node: a node whose fixings violate a row is pruned
//! without a relaxation solve, and a row that one more fixing would violate fixes that binary
//! the other way.
//!
//! A proof `Σ aⱼ xⱼ ≤ b` becomes a row over the binaries the node had fixed: each continuous
//! variable and each free binary is replaced by its smallest contribution over the root bounds
//! (over [0, 1]), which keeps the row valid and, for the free binaries, the node's violation
//! unchanged. The fixings that contribute least to the violation are then dropped while it
//! stays above the tolerance, so the row names a small set of decisions that cannot hold
//! together. SCIP calls this dual proof analysis; HiGHS keeps such rows in its conflict pool.

use crate::solve::presolve::min_contribution;
use crate::solve::relaxation::Proof;

/// Rows kept at most; a full pool replaces its oldest row.
const CAPACITY: usize = 4000;
/// Longer rows are not kept: they rarely fire and cost a pass at every node.
const MAX_LEN: usize = 24;
/// A row prunes or fixes only when its activity passes the right side by more than this
/// (relative to `1 + |rhs|`).
const TOL: f64 = 1e-6;
/// A proof is learnt only when the node violates its row by more than this (relative).
const LEARN_TOL: f64 = 1e-5;

/// One learnt row `Σ aₖ xₖ ≤ rhs` over binaries.
#[derive(Clone, Debug)]
struct Conflict {
    terms: Vec<(usize, f64)>,
    rhs: f64,
    /// The cutoff the proof assumed (+∞ for a proof of infeasibility): the row excludes only
    /// points whose objective is above it.
    cutoff: f64,
}

/// What [`ConflictPool::propagate`] found at a node.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Propagated {
    /// No row applies.
    Nothing,
    /// Some binaries were fixed.
    Fixed {
        /// Binaries fixed.
        count: usize,
        /// The fixings exclude only points with objective above this.
        cutoff: f64,
    },
    /// A row is violated.
    Pruned {
        /// The node holds no point with objective at most this.
        cutoff: f64,
    },
}

/// The learnt rows and their counters.
#[derive(Clone, Debug, Default)]
pub struct ConflictPool {
    rows: Vec<Conflict>,
    /// Where the next row goes once the pool is full.
    next: usize,
    /// Rows learnt so far.
    pub learnt: u64,
}

impl ConflictPool {
    /// Learns the row of `proof` at a node with bounds `lo`, `hi` (binaries fixed by branching
    /// and propagation), continuous variables bounded by `root_lo`, `root_hi` at every node.
    /// `cutoff` is the cutoff the proof assumed. Returns whether a row was kept.
    pub fn learn(
        &mut self,
        proof: &Proof,
        (lo, hi): (&[f64], &[f64]),
        (root_lo, root_hi): (&[f64], &[f64]),
        binary: &[bool],
        cutoff: f64,
    ) -> bool {
        let mut rhs = proof.rhs;
        // (variable, coefficient, part of the violation it carries)
        let mut fixed: Vec<(usize, f64, f64)> = Vec::new();
        for &(j, a) in &proof.terms {
            if binary[j] {
                let least = a.min(0.0);
                if lo[j] == hi[j] {
                    let weight = a * lo[j] - least;
                    if weight > 0.0 {
                        fixed.push((j, a, weight));
                        continue;
                    }
                }
                rhs -= least;
            } else {
                let least = min_contribution(a, root_lo[j], root_hi[j]);
                if !least.is_finite() {
                    return false;
                }
                rhs -= least;
            }
        }
        let mut violation: f64 = fixed.iter().map(|&(j, a, _)| a * lo[j]).sum::<f64>() - rhs;
        let margin = |rhs: f64| LEARN_TOL * (1.0 + rhs.abs());
        if !rhs.is_finite() || violation <= margin(rhs) {
            return false;
        }
        fixed.sort_by(|a, b| a.2.total_cmp(&b.2).then(a.0.cmp(&b.0)));
        let mut keep = Vec::with_capacity(fixed.len());
        for (k, &(j, a, weight)) in fixed.iter().enumerate() {
            let rest = fixed.len() - k - 1;
            let relaxed = rhs - a.min(0.0);
            if rest > 0 && violation - weight > margin(relaxed) {
                violation -= weight;
                rhs = relaxed;
            } else {
                keep.push((j, a));
            }
        }
        if keep.len() > MAX_LEN {
            return false;
        }
        keep.sort_by_key(|t| t.0);
        let row = Conflict {
            terms: keep,
            rhs,
            cutoff,
        };
        if self.rows.len() < CAPACITY {
            self.rows.push(row);
        } else {
            self.rows[self.next] = row;
            self.next = (self.next + 1) % CAPACITY;
        }
        self.learnt += 1;
        true
    }

    /// Applies every row to the binary bounds `lo`, `hi` (until nothing changes, at most three
    /// sweeps): fixes what a row forces, or reports a violated row.
    pub fn propagate(&self, lo: &mut [f64], hi: &mut [f64]) -> Propagated {
        let mut count = 0;
        let mut cutoff = f64::INFINITY;
        for _ in 0..3 {
            let mut changed = false;
            for row in &self.rows {
                let tol = TOL * (1.0 + row.rhs.abs());
                let min: f64 = row
                    .terms
                    .iter()
                    .map(|&(j, a)| min_contribution(a, lo[j], hi[j]))
                    .sum();
                if min > row.rhs + tol {
                    return Propagated::Pruned {
                        cutoff: row.cutoff.min(cutoff),
                    };
                }
                for &(j, a) in &row.terms {
                    if lo[j] < hi[j] && min + a.abs() > row.rhs + tol {
                        if a > 0.0 {
                            hi[j] = lo[j];
                        } else {
                            lo[j] = hi[j];
                        }
                        count += 1;
                        changed = true;
                        cutoff = cutoff.min(row.cutoff);
                    }
                }
            }
            if !changed {
                break;
            }
        }
        if count == 0 {
            Propagated::Nothing
        } else {
            Propagated::Fixed { count, cutoff }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A proof over two binaries and a continuous variable: `x0 + x1 + y ≤ 1.5` with
    /// `y ∈ [0, 1]` reads `x0 + x1 ≤ 1.5` over the binaries; a node with both fixed at 1
    /// violates it. The learnt row prunes every node with both at 1 and fixes the other binary
    /// to 0 where one is at 1.
    #[test]
    fn a_learnt_row_prunes_and_fixes() {
        let proof = Proof {
            terms: vec![(0, 1.0), (1, 1.0), (2, 1.0)],
            rhs: 1.5,
        };
        let binary = [true, true, false];
        let (root_lo, root_hi) = ([0.0, 0.0, 0.0], [1.0, 1.0, 1.0]);
        let mut pool = ConflictPool::default();
        let node = ([1.0, 1.0, 0.0], [1.0, 1.0, 1.0]);
        assert!(pool.learn(
            &proof,
            (&node.0, &node.1),
            (&root_lo, &root_hi),
            &binary,
            7.0
        ));
        let (mut lo, mut hi) = ([1.0, 1.0, 0.0], [1.0, 1.0, 1.0]);
        assert_eq!(
            pool.propagate(&mut lo, &mut hi),
            Propagated::Pruned { cutoff: 7.0 }
        );
        let (mut lo, mut hi) = ([0.0, 1.0, 0.0], [1.0, 1.0, 1.0]);
        assert_eq!(
            pool.propagate(&mut lo, &mut hi),
            Propagated::Fixed {
                count: 1,
                cutoff: 7.0
            }
        );
        assert_eq!(hi[0], 0.0);
        let (mut lo, mut hi) = ([0.0, 0.0, 0.0], [1.0, 1.0, 1.0]);
        assert_eq!(pool.propagate(&mut lo, &mut hi), Propagated::Nothing);
    }

    /// Fixings that carry no part of the violation are dropped: `x0 + x1 + x2 ≤ 0.5` at a
    /// node with x0 = 1, x1 = 0 (no part of it) and x2 free learns `x0 ≤ 0.5`, which fixes
    /// x0 to 0 at every node.
    #[test]
    fn a_learnt_row_keeps_only_the_fixings_that_violate_it() {
        let proof = Proof {
            terms: vec![(0, 1.0), (1, 1.0), (2, 1.0)],
            rhs: 0.5,
        };
        let binary = [true; 3];
        let ones = [1.0; 3];
        let mut pool = ConflictPool::default();
        let node = ([1.0, 0.0, 0.0], [1.0, 0.0, 1.0]);
        assert!(pool.learn(&proof, (&node.0, &node.1), (&[0.0; 3], &ones), &binary, 1.0));
        assert_eq!(pool.rows[0].terms, vec![(0, 1.0)]);
        let (mut lo, mut hi) = ([0.0; 3], ones);
        assert_eq!(
            pool.propagate(&mut lo, &mut hi),
            Propagated::Fixed {
                count: 1,
                cutoff: 1.0
            }
        );
        assert_eq!(hi, [0.0, 1.0, 1.0]);
    }

    /// A proof through a continuous variable without a finite bound on its side says nothing
    /// about the binaries and is not learnt; nor is one the node does not violate.
    #[test]
    fn unbounded_or_satisfied_proofs_are_not_learnt() {
        let binary = [true, false];
        let mut pool = ConflictPool::default();
        let proof = Proof {
            terms: vec![(0, 1.0), (1, -1.0)],
            rhs: 0.5,
        };
        let node = ([1.0, 0.0], [1.0, f64::INFINITY]);
        let root = ([0.0, 0.0], [1.0, f64::INFINITY]);
        assert!(!pool.learn(&proof, (&node.0, &node.1), (&root.0, &root.1), &binary, 1.0));
        let proof = Proof {
            terms: vec![(0, 1.0)],
            rhs: 1.5,
        };
        assert!(!pool.learn(&proof, (&node.0, &node.1), (&root.0, &root.1), &binary, 1.0));
        assert_eq!(pool.learnt, 0);
    }
}
