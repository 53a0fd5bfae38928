//! The outcome of a closed-loop run and its writers.
//!
//! Consumes: the trace and logs produced by [`super::run`]. Produces: the per-explorer
//! statistics, the cumulative control effort, `trace.csv`, `solves.csv`, `summary.json`,
//! `summary.txt` and the four SVG figures. Every writer is deterministic: the solve times, the
//! only values that differ between identical runs, are kept in [`SolveRecord::seconds`] for
//! callers (progress lines, the Python binding) and written to no file.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use nalgebra::DVector;

use super::planner::{PlanFailure, SolveStats, SolveStatus, StoppedBy};
use super::setup::{SimSetup, SolveLimits};
use super::svg::{self, PlotRegion};
use super::trace::Trace;
use crate::diag::{Diagnostic, codes};

/// Why a solve was requested.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SolveReason {
    /// The first solve, at ℓ = 0 (line 3 of Algorithm 1).
    Initial,
    /// At least one explorer was serviced.
    Service,
    /// An explorer inside the goal region had its estimate reset.
    GoalReset,
    /// The plan was used up (ℓ ≥ ℓ* + N).
    PlanUsedUp,
    /// The re-solve period (`SimSetup::resolve_every`) elapsed.
    Periodic,
    /// The previous solve failed.
    Retry,
}

/// One entry of the solve log.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SolveRecord {
    /// The step ℓ of the solve.
    pub step: usize,
    /// Why it was requested.
    pub reason: SolveReason,
    /// How the solve ended (`malformed` for a plan of the wrong shape).
    pub status: SolveStatus,
    /// What ended the solve: a proof or which limit.
    pub stopped_by: StoppedBy,
    /// Objective value, when reported.
    pub objective: Option<f64>,
    /// Branch-and-bound nodes.
    pub nodes: u64,
    /// Wall-clock seconds reported by the planner (written to no file: they differ between
    /// identical runs).
    #[serde(skip)]
    pub seconds: f64,
    /// Number of input components clamped to the relay's input bounds.
    pub clamped: usize,
    /// The failure message, when the planner failed.
    pub failure: Option<String>,
    /// HiGHS with presolve found the model infeasible and the plan is that of a second run
    /// with presolve off ([`SolveStats::presolve_retried`]; written to no file, `-v` shows
    /// it). A failed solve says so in `failure`.
    #[serde(skip)]
    pub presolve_retried: bool,
}

impl SolveRecord {
    pub(crate) fn solved(step: usize, reason: SolveReason, s: SolveStats, clamped: usize) -> Self {
        Self {
            step,
            reason,
            status: s.status,
            stopped_by: s.stopped_by,
            objective: s.objective,
            nodes: s.nodes,
            seconds: s.seconds,
            clamped,
            failure: None,
            presolve_retried: s.presolve_retried,
        }
    }

    pub(crate) fn failed(step: usize, reason: SolveReason, f: PlanFailure) -> Self {
        Self {
            step,
            reason,
            status: f.status,
            stopped_by: f.stopped_by,
            objective: None,
            nodes: 0,
            seconds: 0.0,
            clamped: 0,
            failure: Some(f.message),
            presolve_retried: false,
        }
    }
}

/// Why the run stopped; `step` is the last recorded step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case", tag = "rule")]
pub enum StopReason {
    /// Every explorer within R_f (Algorithm 1's loop condition).
    GoalReached {
        /// Last step.
        step: usize,
    },
    /// Every explorer within R_f for `k` consecutive steps.
    Settled {
        /// Last step.
        step: usize,
        /// Consecutive steps required.
        k: u32,
    },
    /// The step limit was reached.
    StepLimit {
        /// Last step.
        step: usize,
    },
    /// The planner failed under the `Stop` policy.
    PlannerFailure {
        /// Last step.
        step: usize,
    },
    /// A state became non-finite at this step (not recorded).
    Diverged {
        /// The step whose state is non-finite.
        step: usize,
    },
    /// The observer asked the run to stop (Ctrl-C, SIGTERM); `step` is the last recorded step.
    Interrupted {
        /// Last step.
        step: usize,
    },
    /// The realised trace decided the spec (`SimSetup::stop_when_decided`).
    Decided {
        /// Last step.
        step: usize,
        /// Strongly satisfied (`true`) or violated (`false`).
        satisfied: bool,
    },
}

impl StopReason {
    /// The step at which the run stopped.
    pub fn step(self) -> usize {
        match self {
            Self::GoalReached { step }
            | Self::Settled { step, .. }
            | Self::StepLimit { step }
            | Self::PlannerFailure { step }
            | Self::Diverged { step }
            | Self::Interrupted { step }
            | Self::Decided { step, .. } => step,
        }
    }

    /// A short name of the rule that fired.
    pub fn name(self) -> &'static str {
        match self {
            Self::GoalReached { .. } => "goal_reached",
            Self::Settled { .. } => "settled",
            Self::StepLimit { .. } => "step_limit",
            Self::PlannerFailure { .. } => "planner_failure",
            Self::Diverged { .. } => "diverged",
            Self::Interrupted { .. } => "interrupted",
            Self::Decided {
                satisfied: true, ..
            } => "decided_satisfied",
            Self::Decided {
                satisfied: false, ..
            } => "decided_violated",
        }
    }
}

/// Statistics of one explorer over a run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ExplorerStats {
    /// The explorer's name.
    pub name: String,
    /// Steps at which it was serviced.
    pub service_instants: Vec<usize>,
    /// Steps at which ζ = 1 but the true distance exceeded R.
    pub missed_services: Vec<usize>,
    /// Largest gap in samples between consecutive services, counting from step 0.
    pub largest_gap: usize,
    /// Samples from the last service (or step 0) to the last step.
    pub open_gap: usize,
    /// Largest recorded ‖e₁‖ (pre-reset values).
    pub max_e1: f64,
    /// ‖e‖ = ‖x_g − x‖ at the end.
    pub final_error: f64,
    /// ‖y − Cx_g‖ at the end.
    pub final_goal_distance: f64,
}

impl ExplorerStats {
    pub(crate) fn new(name: &str) -> Self {
        Self {
            name: name.to_owned(),
            service_instants: Vec::new(),
            missed_services: Vec::new(),
            largest_gap: 0,
            open_gap: 0,
            max_e1: 0.0,
            final_error: 0.0,
            final_goal_distance: 0.0,
        }
    }

    pub(crate) fn finish(&mut self, last_step: usize) {
        let mut prev = 0usize;
        let mut gap = 0usize;
        for &s in &self.service_instants {
            gap = gap.max(s - prev);
            prev = s;
        }
        self.largest_gap = gap;
        self.open_gap = last_step.saturating_sub(prev);
    }
}

/// Run parameters the writers need.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RunMeta {
    /// Sampling period T_s.
    pub ts: f64,
    /// Horizon N.
    pub horizon: usize,
    /// Seed of the disturbances.
    pub seed: u64,
    /// Service distance η.
    pub eta: f64,
    /// Communication radius R.
    pub comm_radius: f64,
    /// Goal radius R_f.
    pub goal_radius: f64,
    /// V_T, when given.
    pub v_t: Option<f64>,
    /// Relay output names.
    pub relay_outputs: Vec<String>,
    /// Relay input names.
    pub relay_inputs: Vec<String>,
    /// Explorer names, with their output names.
    pub explorers: Vec<(String, Vec<String>)>,
    /// The plan-view axes (output indices).
    pub plane_axes: [usize; 2],
    /// The goal centre Cx_g on the plan-view axes (from the first explorer's C).
    pub goal_plane: [f64; 2],
    /// The limits each solve ran under.
    pub solve_limits: SolveLimits,
}

/// Everything a closed-loop run produced.
#[derive(Clone, Debug, PartialEq)]
pub struct SimResult {
    /// One row per step.
    pub trace: Trace,
    /// Every solve, in order.
    pub solves: Vec<SolveRecord>,
    /// Per-explorer statistics.
    pub explorers: Vec<ExplorerStats>,
    /// N̄: the first step at which every explorer was within R_f.
    pub n_bar: Option<usize>,
    /// Σ_{j=0}^{N̄} ‖u₀^j‖₂ (over every recorded step when N̄ is not reached), with u₀^{N̄}
    /// the input the plan held at N̄ before any re-solve there: the effort of the paper's run,
    /// which stops at N̄, whatever the termination rule.
    pub effort_l2: f64,
    /// Σ_{j=0}^{N̄} ‖u₀^j‖₁ (same range).
    pub effort_l1: f64,
    /// Why the run stopped.
    pub stop: StopReason,
    /// Run parameters.
    pub meta: RunMeta,
}

#[derive(serde::Serialize)]
struct SummaryJson<'a> {
    termination: &'a StopReason,
    interrupted: bool,
    last_step: usize,
    n_bar: Option<usize>,
    effort_l2: f64,
    effort_l1: f64,
    solves: usize,
    failed_solves: usize,
    stopped_by: StopCounts,
    explorers: &'a [ExplorerStats],
    solve_log: &'a [SolveRecord],
    meta: &'a RunMeta,
}

/// How many solves each [`StoppedBy`] ended.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct StopCounts {
    /// Proven optimal within the gap, or infeasible.
    pub proven: usize,
    /// Stopped by the node limit.
    pub node_limit: usize,
    /// Stopped by the time limit.
    pub time_limit: usize,
    /// Stopped otherwise (numerical trouble, malformed plans).
    pub other: usize,
}

impl StopCounts {
    /// Counts `solves` by what ended them.
    pub fn of(solves: &[SolveRecord]) -> Self {
        let mut c = Self::default();
        for s in solves {
            match s.stopped_by {
                StoppedBy::Proven => c.proven += 1,
                StoppedBy::NodeLimit => c.node_limit += 1,
                StoppedBy::TimeLimit => c.time_limit += 1,
                StoppedBy::Other => c.other += 1,
            }
        }
        c
    }
}

fn write_err(path: &Path, e: &std::io::Error) -> Diagnostic {
    Diagnostic::error(
        codes::E0656_SIM_WRITE_FAILED,
        format!("cannot write `{}`: {e}", path.display()),
    )
    .with_help("check that the output directory exists and is writable")
}

impl SimResult {
    pub(crate) fn new(
        setup: &SimSetup,
        trace: Trace,
        solves: Vec<SolveRecord>,
        explorers: Vec<ExplorerStats>,
        (n_bar, paper_input): (Option<usize>, Option<DVector<f64>>),
        stop: StopReason,
    ) -> Self {
        let u_cols: Vec<usize> = setup
            .relay
            .input_names
            .iter()
            .filter_map(|u| trace.column_index(&format!("relay.u.{u}")))
            .collect();
        let last = n_bar.map_or(trace.len(), |n| (n + 1).min(trace.len()));
        let (mut l2, mut l1) = (0.0, 0.0);
        for (j, row) in trace.rows()[..last].iter().enumerate() {
            let u: Vec<f64> = match &paper_input {
                Some(p) if Some(j) == n_bar => p.iter().copied().collect(),
                _ => u_cols.iter().map(|&c| row[c]).collect(),
            };
            l2 += u.iter().map(|v| v * v).sum::<f64>().sqrt();
            l1 += u.iter().map(|v| v.abs()).sum::<f64>();
        }
        let [ax, ay] = setup.plane_axes;
        let goal_plane = setup
            .explorers
            .first()
            .map(|e| {
                let g = &e.c * &setup.goal;
                [g[ax], g[ay]]
            })
            .unwrap_or([0.0, 0.0]);
        let meta = RunMeta {
            ts: setup.ts,
            horizon: setup.horizon,
            seed: setup.seed,
            eta: setup.eta,
            comm_radius: setup.comm_radius,
            goal_radius: setup.goal_radius,
            v_t: setup.v_t,
            relay_outputs: setup.relay.output_names.clone(),
            relay_inputs: setup.relay.input_names.clone(),
            explorers: setup
                .explorers
                .iter()
                .map(|e| (e.name.clone(), e.output_names.clone()))
                .collect(),
            plane_axes: setup.plane_axes,
            goal_plane,
            solve_limits: setup.solve_limits,
        };
        Self {
            trace,
            solves,
            explorers,
            n_bar,
            effort_l2: l2,
            effort_l1: l1,
            stop,
            meta,
        }
    }

    /// The statistics of the explorer called `name`.
    pub fn explorer(&self, name: &str) -> Option<&ExplorerStats> {
        self.explorers.iter().find(|e| e.name == name)
    }

    /// Warnings for failed solves and an error for a diverged run, in step order.
    pub fn diagnostics(&self) -> Vec<Diagnostic> {
        let mut out: Vec<Diagnostic> = self
            .solves
            .iter()
            .filter_map(|s| {
                let msg = s.failure.as_ref()?;
                let code = if s.status == SolveStatus::Malformed {
                    codes::E0654_SIM_PLAN_MALFORMED
                } else {
                    codes::E0653_SIM_PLANNER_FAILED
                };
                Some(
                    Diagnostic::warning(
                        code,
                        format!(
                            "planner failed at step `{}` (`{}`): {msg}",
                            s.step, s.status
                        ),
                    )
                    .with_help("relax the spec or the input bounds, or lengthen the horizon"),
                )
            })
            .collect();
        if let StopReason::Diverged { step } = self.stop {
            out.push(
                Diagnostic::error(
                    codes::E0655_SIM_DIVERGED,
                    format!("a simulated state became non-finite at step `{step}`"),
                )
                .with_help("check that the closed loop A − BBᵀP is stable and the inputs bounded"),
            );
        }
        out
    }

    /// `summary.json`: termination, N̄, efforts, per-explorer statistics, the solve log
    /// (without times) and the run parameters, in this field order.
    pub fn summary_json(&self) -> String {
        let s = SummaryJson {
            termination: &self.stop,
            interrupted: matches!(self.stop, StopReason::Interrupted { .. }),
            last_step: self.stop.step(),
            n_bar: self.n_bar,
            effort_l2: self.effort_l2,
            effort_l1: self.effort_l1,
            solves: self.solves.len(),
            failed_solves: self.solves.iter().filter(|s| s.failure.is_some()).count(),
            stopped_by: StopCounts::of(&self.solves),
            explorers: &self.explorers,
            solve_log: &self.solves,
            meta: &self.meta,
        };
        let mut text = serde_json::to_string_pretty(&s).unwrap_or_default();
        text.push('\n');
        text
    }

    /// `solves.csv`: one line per solve, with what ended it (no times: the file is the same
    /// for identical runs).
    pub fn solves_csv(&self) -> String {
        let mut s = String::from("step,reason,status,stopped_by,objective,nodes,clamped\n");
        for r in &self.solves {
            let reason = serde_json::to_string(&r.reason).unwrap_or_default();
            let obj = r.objective.map(|o| format!("{o:.6}")).unwrap_or_default();
            let _ = writeln!(
                s,
                "{},{},{},{},{obj},{},{}",
                r.step,
                reason.trim_matches('"'),
                r.status,
                r.stopped_by.as_str(),
                r.nodes,
                r.clamped
            );
        }
        s
    }

    /// The human-readable summary table.
    pub fn summary_text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "termination: {} at step {}",
            self.stop.name(),
            self.stop.step()
        );
        match self.n_bar {
            Some(n) => {
                let _ = writeln!(s, "N̄ (all within R_f): {n}");
            }
            None => {
                let _ = writeln!(s, "N̄ (all within R_f): not reached");
            }
        }
        let _ = writeln!(
            s,
            "cumulative control effort: {:.6} (2-norm), {:.6} (1-norm)",
            self.effort_l2, self.effort_l1
        );
        let failed = self.solves.iter().filter(|r| r.failure.is_some()).count();
        let _ = writeln!(s, "solves: {} ({failed} failed)", self.solves.len());
        let c = StopCounts::of(&self.solves);
        let _ = writeln!(
            s,
            "solves stopped by: {} proven, {} node limit, {} time limit, {} other (limits per solve: {})",
            c.proven, c.node_limit, c.time_limit, c.other, self.meta.solve_limits
        );
        let _ = writeln!(
            s,
            "{:<12} {:>8} {:>8} {:>8} {:>10} {:>10}",
            "explorer", "services", "max gap", "open gap", "max ‖e1‖", "final ‖e‖"
        );
        for e in &self.explorers {
            let _ = writeln!(
                s,
                "{:<12} {:>8} {:>8} {:>8} {:>10.4} {:>10.4}",
                e.name,
                e.service_instants.len(),
                e.largest_gap,
                e.open_gap,
                e.max_e1,
                e.final_error
            );
        }
        s
    }

    /// Whether the run has explorers (the ‖e₁‖, ‖e₂‖ figures and the goal are drawn only then).
    fn has_explorers(&self) -> bool {
        !self.meta.explorers.is_empty()
    }

    /// Figure (a): the relay's inputs over time.
    pub fn svg_inputs(&self) -> String {
        svg::inputs_figure(self)
    }

    /// Figure (b): the plan view of the relay and explorer trajectories with `regions`.
    pub fn svg_plan(&self, regions: &[PlotRegion]) -> String {
        svg::plan_figure(self, regions)
    }

    /// Figure (c): ‖e₁ᵢ‖ over time with the V_T line.
    pub fn svg_e1(&self) -> String {
        svg::norm_figure(self, "e1", "‖e₁‖", self.meta.v_t)
    }

    /// Figure (d): ‖e₂ᵢ‖ over time.
    pub fn svg_e2(&self) -> String {
        svg::norm_figure(self, "e2", "‖e₂‖", None)
    }

    /// The files of a run, by name: `trace.csv`, `solves.csv`, `summary.json`, `summary.txt`
    /// and the figures `fig_inputs.svg`, `fig_plan.svg` and, with explorers, `fig_e1.svg`,
    /// `fig_e2.svg`.
    pub fn files(&self, regions: &[PlotRegion]) -> Vec<(&'static str, String)> {
        let mut files = vec![
            ("trace.csv", self.trace.to_csv()),
            ("solves.csv", self.solves_csv()),
            ("summary.json", self.summary_json()),
            ("summary.txt", self.summary_text()),
            ("fig_inputs.svg", self.svg_inputs()),
            ("fig_plan.svg", self.svg_plan(regions)),
        ];
        if self.has_explorers() {
            files.push(("fig_e1.svg", self.svg_e1()));
            files.push(("fig_e2.svg", self.svg_e2()));
        }
        files
    }

    /// Writes [`SimResult::files`] into the existing directory `dir`; returns the paths written.
    pub fn write_all(
        &self,
        dir: &Path,
        regions: &[PlotRegion],
    ) -> Result<Vec<PathBuf>, Diagnostic> {
        let files = self.files(regions);
        let mut written = Vec::with_capacity(files.len());
        for (name, text) in files {
            let path = dir.join(name);
            std::fs::write(&path, text).map_err(|e| write_err(&path, &e))?;
            written.push(path);
        }
        Ok(written)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_count_from_step_zero_and_to_the_end() {
        let mut s = ExplorerStats::new("e");
        s.service_instants = vec![3, 10, 12];
        s.finish(20);
        assert_eq!((s.largest_gap, s.open_gap), (7, 8));
        let mut never = ExplorerStats::new("n");
        never.finish(5);
        assert_eq!((never.largest_gap, never.open_gap), (0, 5));
    }
}
