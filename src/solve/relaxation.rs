//! The convex relaxation seen by the search.
//!
//! Consumes: variable bounds chosen by the search. Produces: a [`RelaxOutcome`] (status, point,
//! objective). [`crate::solve::clarabel::ClarabelRelaxation`] is the real implementation; the
//! trait keeps [`crate::solve::bnb`] testable on hand-made relaxations.

/// Result class of one relaxation solve.
#[derive(Clone, Debug, PartialEq)]
pub enum RelaxStatus {
    /// Solved; `x` and `objective` are meaningful.
    Optimal,
    /// Proven infeasible under the given bounds.
    Infeasible,
    /// Unbounded below under the given bounds.
    Unbounded,
    /// The solver gave up (iteration limit, numerical error); nothing is proven.
    Failed(String),
}

/// One relaxation solve.
#[derive(Clone, Debug, PartialEq)]
pub struct RelaxOutcome {
    /// Result class.
    pub status: RelaxStatus,
    /// The point (length = number of variables; zeros unless `Optimal`).
    pub x: Vec<f64>,
    /// Objective value at `x` including the constant (meaningful when `Optimal`).
    pub objective: f64,
    /// The solver reached only its reduced accuracy (Clarabel's `Almost*` statuses).
    pub inaccurate: bool,
    /// Iterations the solver took.
    pub iterations: u64,
}

impl RelaxOutcome {
    /// An outcome without a point.
    pub fn without_point(status: RelaxStatus, n: usize) -> Self {
        Self {
            status,
            x: vec![0.0; n],
            objective: f64::INFINITY,
            inaccurate: false,
            iterations: 0,
        }
    }
}

/// A convex relaxation whose variable bounds can be changed between solves.
pub trait Relaxation {
    /// Number of variables.
    fn n_vars(&self) -> usize;

    /// Solves with the bounds `lo ≤ x ≤ hi` (both of length [`Relaxation::n_vars`]).
    fn solve(&mut self, lo: &[f64], hi: &[f64]) -> RelaxOutcome;
}
