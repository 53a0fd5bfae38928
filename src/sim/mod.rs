//! The closed-loop relay–explorer simulator (Algorithm 1 of the paper).
//!
//! Consumes: a [`SimSetup`] of numbers (discrete relay model, continuous explorer models with
//! their Riccati P, goal, radii, seed, step limit, termination and failure policies) and a
//! [`Planner`] that computes the relay's inputs over the receding horizon. Produces: a
//! [`SimResult`] — the trace (columns as the trace checker reads them), the solve log,
//! per-explorer service statistics, the cumulative control effort and the termination reason —
//! with CSV, JSON, text and SVG writers.
//!
//! The stages: [`setup`] (types and validation), [`rng`] (seeded disturbance streams),
//! [`explorer`] (plant, observer with resets, controller), [`mission`] (setup from a lowered
//! mission), [`planner`] (the MILP-sol interface), [`observer`] (progress and interruption),
//! [`run`] (the loop), [`trace`], [`result`]
//! and [`svg`] (outputs). See `docs/simulation.md`.

pub mod explorer;
pub mod mission;
pub mod observer;
pub mod planner;
pub mod result;
pub mod rng;
pub mod run;
pub mod setup;
pub mod svg;
pub mod trace;

pub use explorer::{Explorer, LinearStep};
pub use mission::{DEFAULT_MAX_STEPS, plot_regions, setup_from_mission};
pub use observer::{NoObserver, Observer, StepView};
pub use planner::{
    FnPlanner, Plan, PlanFailure, PlanRequest, Planner, SolveStats, SolveStatus, StoppedBy,
    ZeroPlanner,
};
pub use result::{
    ExplorerStats, RunMeta, SimResult, SolveReason, SolveRecord, StopCounts, StopReason,
};
pub use run::{run, run_observed};
pub use setup::{
    DEFAULT_RK4_SUBSTEPS, DEFAULT_V_MIN, ExplorerSetup, FailurePolicy, RelaySetup, SimSetup,
    SolveLimits, Termination,
};
pub use svg::{PlotRegion, PlotShape};
pub use trace::Trace;
