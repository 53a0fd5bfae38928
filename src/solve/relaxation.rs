//! The convex relaxation seen by the search.
//!
//! Consumes: variable bounds chosen by the search, and optionally a wall-clock deadline
//! ([`Relaxation::set_deadline`]). Produces: a [`RelaxOutcome`] (status, point, objective).
//! [`crate::solve::lp::Simplex`] (linear models) and
//! [`crate::solve::clarabel::ClarabelRelaxation`] (cones, quadratic objectives) are the real
//! implementations; the trait keeps [`crate::solve::bnb`] testable on hand-made relaxations.

use std::time::Instant;

/// Result class of one relaxation solve.
#[derive(Clone, Debug, PartialEq)]
pub enum RelaxStatus {
    /// Solved; `x` and `objective` are meaningful.
    Optimal,
    /// Proven infeasible under the given bounds.
    Infeasible,
    /// The solve of [`Relaxation::solve_with_cutoff`] stopped once it proved the optimum above
    /// the caller's cutoff; `objective` is that bound (above the cutoff), there is no point.
    Cutoff,
    /// Unbounded below under the given bounds.
    Unbounded,
    /// The caller's iteration limit of [`Relaxation::solve_limited`] stopped the solve;
    /// `objective` is a valid lower bound on the relaxation's optimum (−∞ when none is known).
    IterationLimit,
    /// The deadline of [`Relaxation::set_deadline`] passed during the solve; nothing is
    /// proven: no point, no bound (`objective` is −∞), and not infeasibility. The search ends
    /// with [`crate::solve::Status::TimeLimit`].
    TimeLimit,
    /// The solver gave up (its own iteration limit, numerical error); nothing is proven.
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

    /// A solve the deadline stopped after `iterations` iterations: no point, no bound.
    pub fn out_of_time(n: usize, iterations: u64) -> Self {
        Self {
            objective: f64::NEG_INFINITY,
            iterations,
            ..Self::without_point(RelaxStatus::TimeLimit, n)
        }
    }
}

/// A linear inequality `Σ aⱼ xⱼ ≤ rhs` over the structural variables, proved by the duals of
/// a solve (a *dual proof*): it holds at every point that satisfies the relaxation's rows
/// (whatever the variable bounds) and, for a proof from the objective, has an objective at most
/// the cutoff of that solve. The bounds of the solve that produced it violate it.
#[derive(Clone, Debug, PartialEq)]
pub struct Proof {
    /// `(variable, coefficient)` pairs.
    pub terms: Vec<(usize, f64)>,
    /// Right-hand side.
    pub rhs: f64,
}

/// A convex relaxation whose variable bounds can be changed between solves.
pub trait Relaxation {
    /// Number of variables.
    fn n_vars(&self) -> usize;

    /// Solves with the bounds `lo ≤ x ≤ hi` (both of length [`Relaxation::n_vars`]).
    fn solve(&mut self, lo: &[f64], hi: &[f64]) -> RelaxOutcome;

    /// Like [`Relaxation::solve`], but an engine that can stop early after about
    /// `max_iterations` iterations and still prove a bound does so
    /// ([`RelaxStatus::IterationLimit`]). Engines without that ability solve fully.
    fn solve_limited(&mut self, lo: &[f64], hi: &[f64], max_iterations: u64) -> RelaxOutcome {
        let _ = max_iterations;
        self.solve(lo, hi)
    }

    /// Like [`Relaxation::solve_limited`], but an engine that proves a lower bound while it
    /// solves may stop once that bound exceeds `cutoff` ([`RelaxStatus::Cutoff`]): the search
    /// prunes such a node anyway. Engines without that ability solve as `solve_limited`.
    fn solve_with_cutoff(
        &mut self,
        lo: &[f64],
        hi: &[f64],
        max_iterations: u64,
        cutoff: f64,
    ) -> RelaxOutcome {
        let _ = cutoff;
        self.solve_limited(lo, hi, max_iterations)
    }

    /// Every later solve (`solve`, `solve_limited`, `solve_with_cutoff`) stops with
    /// [`RelaxStatus::TimeLimit`] once `deadline` has passed (`None`, the default: no
    /// deadline, and no solve reads the clock). An engine checks the clock at its own cadence:
    /// the simplex every [`crate::solve::lp::CLOCK_EVERY`] iterations, Clarabel at every
    /// interior-point iteration (its `time_limit`). Engines that cannot stop early ignore it.
    fn set_deadline(&mut self, deadline: Option<Instant>) {
        let _ = deadline;
    }

    /// Whether the engine restarts cheaply from a saved state ([`Relaxation::remember`],
    /// [`Relaxation::warm`]); the search only pays for strong branching and saved bases then.
    fn warm_starts(&self) -> bool {
        false
    }

    /// Saves the engine's state, to come back to with [`Relaxation::recall`].
    fn remember(&mut self) {}

    /// Returns to the state saved by the last [`Relaxation::remember`].
    fn recall(&mut self) {}

    /// The warm-start state after the last solve (a simplex basis), if the engine has one.
    fn warm(&self) -> Option<WarmStart> {
        None
    }

    /// Starts the next solve from `state` (as returned by [`Relaxation::warm`]).
    fn set_warm(&mut self, state: &WarmStart) {
        let _ = state;
    }

    /// The dual proof of the last solve, when it ended [`RelaxStatus::Infeasible`] (a Farkas
    /// proof) or above its cutoff ([`RelaxStatus::Cutoff`], or optimal above it) and the engine
    /// can give one; `None` by default.
    fn proof(&self) -> Option<Proof> {
        None
    }
}

/// A saved simplex basis, to restart a node's solve from its parent's.
pub type WarmStart = std::rc::Rc<crate::solve::lp::Basis>;
