//! The closed loop's progress display on standard error.
//!
//! Consumes: the steps and solves a running closed loop reports ([`sim::Observer`]) and the
//! interrupt flag. Produces: on a terminal, one status line redrawn in place — step ℓ,
//! explorers within R_f, solves so far, the last solve's time and status, elapsed time;
//! otherwise (or with `-v`) one line per solve; nothing with `-q`. It also turns the interrupt
//! flag into [`sim::Observer::stop_requested`], announcing the interrupt once.
//!
//! A solve that runs longer than a second shows its incumbent, bound and gap as they move (the
//! built-in solver's progress, `solve::solve_observed`): in the closed loop's status line
//! through [`LiveStatus`], which the planner's solver observer shares with [`Progress`]; for an
//! open-loop solve on a line of its own ([`LiveSolve`]). Both only on a terminal, not with `-q`.

use std::cell::{Cell, RefCell};
use std::io::Write;
use std::time::Instant;

use super::interrupt::Interrupt;
use crate::sim::{self, SolveReason, SolveRecord, StepView};
use crate::solve;

/// Seconds a solve runs before [`LiveSolve`] shows it.
const LIVE_AFTER: f64 = 1.0;

/// The live line of one open-loop solve, redrawn on standard error (a terminal) each time
/// the search's incumbent or bound improves after its first [`LIVE_AFTER`] second.
pub(super) struct LiveSolve {
    shown: Cell<bool>,
}

impl LiveSolve {
    pub(super) fn new() -> Self {
        Self {
            shown: Cell::new(false),
        }
    }

    /// The observer handed to the solver.
    pub(super) fn observe(&self, p: &solve::Progress) {
        if p.seconds < LIVE_AFTER {
            return;
        }
        let mut e = std::io::stderr().lock();
        let _ = write!(e, "\r\x1b[2K{}", live_line(p));
        let _ = e.flush();
        self.shown.set(true);
    }

    /// Clears the line if one was drawn.
    pub(super) fn finish(&self) {
        if self.shown.get() {
            let mut e = std::io::stderr().lock();
            let _ = write!(e, "\r\x1b[2K");
            let _ = e.flush();
        }
    }
}

/// `solving: 3.2 s, 1400 nodes, plan 1258.60, bound 1135.04, gap 9.82 %` (`no plan yet` and no
/// gap before the first incumbent).
fn live_line(p: &solve::Progress) -> String {
    format!("solving: {}", live_figures(p))
}

/// The live line's figures, `3.2 s, 1400 nodes, plan 1258.60, bound 1135.04, gap 9.82 %`.
fn live_figures(p: &solve::Progress) -> String {
    let mut line = format!("{:.1} s, {} nodes, ", p.seconds, p.nodes);
    if p.objective.is_finite() {
        line.push_str(&format!("plan {:.2}", p.objective));
    } else {
        line.push_str("no plan yet");
    }
    if p.bound.is_finite() {
        line.push_str(&format!(", bound {:.2}", p.bound));
        if p.objective.is_finite() {
            let gap = (p.objective - p.bound) / p.objective.abs().max(1e-9);
            line.push_str(&format!(", gap {:.2} %", 100.0 * gap));
        }
    }
    line
}

/// The closed loop's status line while a solve runs: [`Progress`] sets the head (the status
/// line up to `solving at step ℓ (reason)`) when a solve starts and clears it when it ends; the
/// planner's solver observer ([`LiveStatus::observe`]) redraws the line with the solve's
/// figures once it has run for [`LIVE_AFTER`]. The next status line replaces it.
pub(super) struct LiveStatus {
    head: RefCell<Option<(String, Instant)>>,
}

impl LiveStatus {
    pub(super) fn new() -> Self {
        Self {
            head: RefCell::new(None),
        }
    }

    /// The status line for `p`, `None` before [`LIVE_AFTER`] or outside a solve.
    fn line(&self, p: &solve::Progress) -> Option<String> {
        if p.seconds < LIVE_AFTER {
            return None;
        }
        let head = self.head.borrow();
        let (head, started) = head.as_ref()?;
        Some(live_status_line(head, p, started.elapsed().as_secs_f64()))
    }

    /// The observer handed to the planner's solver: redraws the status line on stderr.
    pub(super) fn observe(&self, p: &solve::Progress) {
        if let Some(line) = self.line(p) {
            let mut e = std::io::stderr().lock();
            let _ = write!(e, "\r\x1b[2K{line}");
            let _ = e.flush();
        }
    }
}

/// `step 7 · 2/3 within R_f · 4 solves · last solve 0.25 s optimal · solving at step 7
/// (service): 3.2 s, 1400 nodes, plan 1258.60, bound 1135.04, gap 9.82 % · 45.3 s`.
fn live_status_line(head: &str, p: &solve::Progress, elapsed: f64) -> String {
    format!("{head}: {} · {elapsed:.1} s", live_figures(p))
}

/// How progress is shown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Mode {
    /// Nothing (`-q`).
    Quiet,
    /// One line per solve (no terminal, or `-v`).
    Lines,
    /// One status line redrawn in place (a terminal).
    Status,
}

impl Mode {
    /// `-q` wins over `-v`; a terminal gets the status line unless `-v` asks for lines.
    pub(super) fn choose(quiet: bool, verbose: bool, terminal: bool) -> Self {
        if quiet {
            Self::Quiet
        } else if terminal && !verbose {
            Self::Status
        } else {
            Self::Lines
        }
    }
}

fn reason_name(r: SolveReason) -> &'static str {
    match r {
        SolveReason::Initial => "initial",
        SolveReason::Service => "service",
        SolveReason::GoalReset => "goal reset",
        SolveReason::PlanUsedUp => "plan used up",
        SolveReason::Periodic => "periodic",
        SolveReason::Retry => "retry",
    }
}

/// The progress observer of one run; `label` prefixes every line (e.g. `seed 3`).
pub(super) struct Progress<'a> {
    mode: Mode,
    err: &'a mut dyn Write,
    interrupt: Option<&'a Interrupt>,
    label: String,
    started: Instant,
    view: Option<StepView>,
    last: Option<String>,
    announced: bool,
    live: Option<&'a LiveStatus>,
}

impl<'a> Progress<'a> {
    pub(super) fn new(
        mode: Mode,
        err: &'a mut dyn Write,
        interrupt: Option<&'a Interrupt>,
        label: String,
    ) -> Self {
        Self {
            mode,
            err,
            interrupt,
            label,
            started: Instant::now(),
            view: None,
            last: None,
            announced: false,
            live: None,
        }
    }

    /// Shares the status line with the planner's solver observer (status mode only).
    pub(super) fn with_live(mut self, live: &'a LiveStatus) -> Self {
        self.live = Some(live);
        self
    }

    fn prefix(&self) -> String {
        if self.label.is_empty() {
            String::new()
        } else {
            format!("{}: ", self.label)
        }
    }

    /// The status line up to what is being done: `step ℓ · k/Q within R_f · n solves · last
    /// solve …`.
    fn status_head(&self) -> Option<String> {
        let v = self.view?;
        let last = self
            .last
            .as_ref()
            .map_or_else(String::new, |l| format!(" · last solve {l}"));
        let within = if v.explorers > 0 {
            format!(" · {}/{} within R_f", v.within_goal, v.explorers)
        } else {
            String::new()
        };
        Some(format!(
            "{}step {}{within} · {} solves{last}",
            self.prefix(),
            v.step,
            v.solves
        ))
    }

    fn status(&mut self, doing: &str) {
        let Some(head) = self.status_head() else {
            return;
        };
        let line = format!(
            "{head} · {doing}{:.1} s",
            self.started.elapsed().as_secs_f64()
        );
        let _ = write!(self.err, "\r\x1b[2K{line}");
        let _ = self.err.flush();
    }

    /// Ends the status line (call once the run is over).
    pub(super) fn finish(&mut self) {
        if self.mode == Mode::Status && self.view.is_some() {
            let _ = writeln!(self.err);
        }
    }
}

impl sim::Observer for Progress<'_> {
    fn step(&mut self, view: &StepView) {
        self.view = Some(*view);
        if self.mode == Mode::Status {
            self.status("");
        }
        if !self.announced && self.interrupt.is_some_and(Interrupt::requested) {
            self.announced = true;
            if self.mode != Mode::Quiet {
                if self.mode == Mode::Status {
                    let _ = writeln!(self.err);
                }
                let _ = writeln!(
                    self.err,
                    "{}interrupted at step {}: writing the results so far (interrupt again to exit at once)",
                    self.prefix(),
                    view.step
                );
            }
        }
    }

    fn solve_started(&mut self, step: usize, reason: SolveReason) {
        if self.mode == Mode::Status {
            let doing = format!("solving at step {step} ({})", reason_name(reason));
            if let (Some(live), Some(head)) = (self.live, self.status_head()) {
                *live.head.borrow_mut() = Some((format!("{head} · {doing}"), self.started));
            }
            self.status(&format!("{doing} · "));
        }
    }

    fn solve_finished(&mut self, r: &SolveRecord) {
        if let Some(live) = self.live {
            *live.head.borrow_mut() = None;
        }
        let last = format!("{:.2} s {}", r.seconds, r.status);
        match self.mode {
            Mode::Quiet => {}
            Mode::Status => {
                self.last = Some(last);
                if let Some(v) = &mut self.view {
                    v.solves += 1;
                }
                self.status("");
            }
            Mode::Lines => {
                let within = match self.view {
                    Some(v) if v.explorers > 0 => {
                        format!(" {}/{} within R_f;", v.within_goal, v.explorers)
                    }
                    _ => String::new(),
                };
                let objective = r
                    .objective
                    .map_or_else(String::new, |o| format!(", objective {o:.2}"));
                let retried = if r.presolve_retried {
                    " (infeasible with HiGHS's presolve; re-solved with presolve off)"
                } else {
                    ""
                };
                let _ = writeln!(
                    self.err,
                    "{}solve at step {} ({}): {}{retried}{objective}, {:.2} s;{within} {:.1} s elapsed",
                    self.prefix(),
                    r.step,
                    reason_name(r.reason),
                    r.status,
                    r.seconds,
                    self.started.elapsed().as_secs_f64()
                );
                self.last = Some(last);
            }
        }
    }

    fn stop_requested(&self) -> bool {
        self.interrupt.is_some_and(Interrupt::requested)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::Observer;

    #[test]
    fn the_live_line_names_plan_bound_and_gap_once_they_exist() {
        let at = |objective: f64, bound: f64| solve::Progress {
            seconds: 3.25,
            nodes: 1400,
            objective,
            bound,
        };
        assert_eq!(
            live_line(&at(1258.6, 1135.04)),
            "solving: 3.2 s, 1400 nodes, plan 1258.60, bound 1135.04, gap 9.82 %"
        );
        assert_eq!(
            live_line(&at(f64::INFINITY, 12.27)),
            "solving: 3.2 s, 1400 nodes, no plan yet, bound 12.27"
        );
        assert_eq!(
            live_line(&at(f64::INFINITY, f64::NEG_INFINITY)),
            "solving: 3.2 s, 1400 nodes, no plan yet"
        );
    }

    fn view() -> StepView {
        StepView {
            step: 4,
            max_steps: 100,
            within_goal: 1,
            explorers: 3,
            solves: 2,
        }
    }

    fn record() -> SolveRecord {
        SolveRecord {
            step: 4,
            reason: SolveReason::Service,
            status: crate::sim::SolveStatus::Optimal,
            stopped_by: crate::sim::StoppedBy::Proven,
            objective: Some(12.5),
            nodes: 3,
            seconds: 0.25,
            clamped: 0,
            failure: None,
            presolve_retried: false,
        }
    }

    fn at(seconds: f64) -> solve::Progress {
        solve::Progress {
            seconds,
            nodes: 1400,
            objective: 1258.6,
            bound: 1135.04,
        }
    }

    #[test]
    fn the_status_line_shows_a_long_solve_then_returns() {
        assert_eq!(
            live_status_line(
                "step 4 · 2 solves · solving at step 4 (service)",
                &at(3.25),
                45.31
            ),
            "step 4 · 2 solves · solving at step 4 (service): 3.2 s, 1400 nodes, plan 1258.60, bound 1135.04, gap 9.82 % · 45.3 s"
        );
        let live = LiveStatus::new();
        let mut buf = Vec::new();
        {
            let mut p = Progress::new(Mode::Status, &mut buf, None, String::new()).with_live(&live);
            p.step(&view());
            assert_eq!(live.line(&at(3.25)), None, "no solve running");
            p.solve_started(4, SolveReason::Service);
            assert_eq!(live.line(&at(0.5)), None, "shown only after a second");
            let line = live.line(&at(3.25)).unwrap_or_default();
            assert!(
                line.starts_with(
                    "step 4 · 1/3 within R_f · 2 solves · solving at step 4 (service): 3.2 s, 1400 nodes, plan 1258.60, bound 1135.04, gap 9.82 % · "
                ),
                "{line}"
            );
            p.solve_finished(&record());
            assert_eq!(live.line(&at(3.25)), None, "the solve is over");
            p.finish();
        }
        // Once the solve ends, the normal status line is drawn again.
        let text = String::from_utf8(buf).unwrap_or_default();
        let last = text.rsplit("\r\x1b[2K").next().unwrap_or_default();
        assert!(
            last.starts_with("step 4 · 1/3 within R_f · 3 solves · last solve 0.25 s optimal · "),
            "{last}"
        );
    }

    #[test]
    fn only_the_status_line_shows_a_running_solve() {
        for mode in [Mode::Lines, Mode::Quiet] {
            let live = LiveStatus::new();
            let mut buf = Vec::new();
            let mut p = Progress::new(mode, &mut buf, None, String::new()).with_live(&live);
            p.step(&view());
            p.solve_started(4, SolveReason::Service);
            assert_eq!(live.line(&at(3.25)), None, "{mode:?}");
        }
    }

    #[test]
    fn quiet_wins_and_a_terminal_gets_the_status_line() {
        assert_eq!(Mode::choose(true, true, true), Mode::Quiet);
        assert_eq!(Mode::choose(false, false, true), Mode::Status);
        assert_eq!(Mode::choose(false, true, true), Mode::Lines);
        assert_eq!(Mode::choose(false, false, false), Mode::Lines);
    }

    #[test]
    fn lines_mode_writes_one_line_per_solve() {
        let mut buf = Vec::new();
        {
            let mut p = Progress::new(Mode::Lines, &mut buf, None, "seed 2".into());
            p.step(&StepView {
                step: 4,
                max_steps: 100,
                within_goal: 1,
                explorers: 3,
                solves: 2,
            });
            p.solve_started(4, SolveReason::Service);
            p.solve_finished(&record());
            assert!(!p.stop_requested());
            p.finish();
        }
        let text = String::from_utf8(buf).unwrap_or_default();
        assert_eq!(text.lines().count(), 1, "{text}");
        assert!(
            text.starts_with(
                "seed 2: solve at step 4 (service): optimal, objective 12.50, 0.25 s; 1/3 within R_f;"
            ),
            "{text}"
        );
    }

    #[test]
    fn lines_mode_names_a_re_solve_without_presolve() {
        let mut buf = Vec::new();
        {
            let mut p = Progress::new(Mode::Lines, &mut buf, None, String::new());
            p.solve_finished(&SolveRecord {
                presolve_retried: true,
                ..record()
            });
        }
        let text = String::from_utf8(buf).unwrap_or_default();
        assert!(
            text.starts_with(
                "solve at step 4 (service): optimal (infeasible with HiGHS's presolve; re-solved \
                 with presolve off), objective 12.50,"
            ),
            "{text}"
        );
    }
}
