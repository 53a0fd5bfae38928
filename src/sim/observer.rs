//! What a running closed loop reports while it runs, and how it is asked to stop.
//!
//! Consumes: calls from [`super::run_observed`] at the start of every step and around every
//! solve. Produces: nothing itself; an [`Observer`] implementation (the CLI's progress display,
//! a test's recorder) decides what to do with them, and may ask the run to stop at the start
//! of the next step ([`Observer::stop_requested`]). The simulator never prints.

use super::result::{SolveReason, SolveRecord};

/// The state of the loop at the start of a step, before its goal check.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StepView {
    /// The step ℓ.
    pub step: usize,
    /// The step limit.
    pub max_steps: usize,
    /// Explorers within R_f of the goal at ℓ.
    pub within_goal: usize,
    /// Number of explorers.
    pub explorers: usize,
    /// Solves done before ℓ.
    pub solves: usize,
}

/// Receives the progress of a run. Every method has an empty default.
pub trait Observer {
    /// Called at the start of every step.
    fn step(&mut self, _view: &StepView) {}

    /// Called before the planner is asked at `step`.
    fn solve_started(&mut self, _step: usize, _reason: SolveReason) {}

    /// Called with the log entry of every solve, successful or not.
    fn solve_finished(&mut self, _record: &SolveRecord) {}

    /// Whether the run should stop at the start of the current step (checked once per step,
    /// after [`Observer::step`]).
    fn stop_requested(&self) -> bool {
        false
    }
}

/// Observes nothing and never asks to stop.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoObserver;

impl Observer for NoObserver {}
