//! `mtlc synth FILE [options]`: plan the relay open loop at ℓ = 0, or run the closed loop with
//! `--simulate`.
//!
//! Consumes: a mission file and the options below. Produces: the plan report (text or JSON) on
//! standard output, diagnostics on standard error, and with `--out DIR` the plan as `plan.csv`
//! (trace format) or the closed loop's `trace.csv`, `solves.csv`, `summary.json`, `summary.txt`,
//! `verdicts.json`, four SVG figures and `report.html`. Exit 4: no plan exists (infeasible);
//! exit 5: the solver stopped without a plan (limits, numerical trouble, HiGHS unavailable);
//! exit 130: the closed loop was interrupted (its files so far are written).

use std::io::{self, IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::str::FromStr;

use clap::{Args, ValueEnum};

use super::check::ReportFormat;
use super::emit::{Loaded, ModelArgs, load, report};
use super::interrupt::Interrupt;
use super::progress::{LiveSolve, LiveStatus, Mode, Progress};
use super::{Exit, Renderer, seeds};
use crate::diag::{Diagnostic, Diagnostics, codes};
use crate::milp::encode::{EncodeOptions, PLAN_MARGIN};
use crate::sim::{self, FailurePolicy, SolveStatus, StopReason, Termination};
use crate::synth::{
    self, DEFAULT_NODE_LIMIT, DEFAULT_REL_GAP, MissionPlanner, SimulationReport, SolveVerdict,
    SolverKind, SynthOptions,
};

/// The solver.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SolverArg {
    /// The built-in branch-and-bound: dual simplex node relaxations, Clarabel for cones.
    Bnb,
    /// HiGHS (linear models; needs a build with `--features highs`).
    Highs,
}

/// The termination rule of the closed loop: `paper` or `settled:K`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TerminationArg(pub Termination);

impl FromStr for TerminationArg {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        if s == "paper" {
            return Ok(Self(Termination::Paper));
        }
        s.strip_prefix("settled:")
            .and_then(|k| k.parse::<u32>().ok())
            .filter(|&k| k >= 1)
            .map(|k| Self(Termination::Settled { k }))
            .ok_or_else(|| format!("expected `paper` or `settled:K` with K ≥ 1, got `{s}`"))
    }
}

/// What the closed loop does when a solve fails.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum OnFailureArg {
    /// Stop the run.
    Stop,
    /// Keep applying the previous plan, then zero input, and re-solve next step.
    Keep,
}

/// Arguments of `mtlc synth`.
#[derive(Debug, Args)]
pub struct SynthArgs {
    /// The mission file (`-` reads standard input).
    pub file: PathBuf,
    /// Encoder options.
    #[command(flatten)]
    pub model: ModelArgs,
    /// The solver.
    #[arg(help_heading = "Solver", long, value_enum, default_value = "bnb")]
    pub solver: SolverArg,
    /// Relative optimality gap at which a solve stops.
    #[arg(help_heading = "Solver", long, default_value_t = DEFAULT_REL_GAP, value_parser = non_negative)]
    pub gap: f64,
    /// Node limit of each solve: the default stopping rule counts work, not seconds, so the
    /// same input gives the same plan on any machine.
    #[arg(help_heading = "Solver", long, value_name = "N", default_value_t = DEFAULT_NODE_LIMIT, value_parser = clap::value_parser!(u64).range(1..))]
    pub node_limit: u64,
    /// Wall-clock limit of each solve, in seconds (at most 1e7; default: none). Opt-in: a
    /// solve it stops depends on the machine's speed and load.
    #[arg(help_heading = "Solver", long, value_name = "SECONDS", value_parser = seconds)]
    pub time_limit: Option<f64>,
    /// Progress of the built-in solver on stderr: 1 a summary per solve, 2 also every improved
    /// plan, 3 also every node.
    #[arg(help_heading = "Solver", long, default_value_t = 0, value_parser = clap::value_parser!(u8).range(0..=3))]
    pub solver_log: u8,
    /// Turn off the built-in solver's neighbourhood search (for comparisons).
    #[arg(help_heading = "Solver", long)]
    pub no_lns: bool,
    /// Closed loop: start each solve cold instead of from the shifted previous plan.
    #[arg(help_heading = "Closed loop", long, requires = "simulate")]
    pub no_warm_start: bool,
    /// Relative margin by which planned predicates are tightened (`EncodeOptions::margin`).
    #[arg(help_heading = "Solver", long, default_value_t = PLAN_MARGIN, value_parser = non_negative)]
    pub margin: f64,
    /// Write the plan (or the closed loop's results) into this directory.
    #[arg(help_heading = "Output", short = 'o', long)]
    pub out: Option<PathBuf>,
    /// Output format of the report.
    #[arg(help_heading = "Output", long, value_enum, default_value = "text")]
    pub format: ReportFormat,
    /// Run the closed loop (Algorithm 1) instead of one open-loop plan.
    #[arg(help_heading = "Closed loop", long)]
    pub simulate: bool,
    /// Step limit of the closed loop, at most 1000000 (default: the mission's `max_steps`, else
    /// 1000).
    #[arg(help_heading = "Closed loop", long, requires = "simulate", value_parser = steps)]
    pub steps: Option<usize>,
    /// Termination rule of the closed loop: `paper` or `settled:K`.
    #[arg(
        help_heading = "Closed loop",
        long,
        default_value = "paper",
        requires = "simulate"
    )]
    pub termination: TerminationArg,
    /// What the closed loop does when a solve fails.
    #[arg(
        help_heading = "Closed loop",
        long,
        value_enum,
        default_value = "stop",
        requires = "simulate"
    )]
    pub on_failure: OnFailureArg,
    /// Re-solve at least every K steps (default: 1 for a mission without explorers, else only
    /// when Algorithm 1 re-solves).
    #[arg(help_heading = "Closed loop", long, value_name = "K", requires = "simulate", value_parser = clap::value_parser!(u32).range(1..))]
    pub resolve_every: Option<u32>,
    /// Disturbance seed of the closed loop (default: the mission's `seed`, else 0).
    #[arg(
        help_heading = "Closed loop",
        long,
        requires = "simulate",
        conflicts_with = "seeds"
    )]
    pub seed: Option<u64>,
    /// One closed loop per seed of the inclusive range `A..B`, in parallel, each written into
    /// `--out DIR/seed-S/`, with one summary table of all of them.
    #[arg(help_heading = "Closed loop", long, value_name = "A..B", requires_all = ["simulate", "out"])]
    pub seeds: Option<SeedRange>,
    /// Closed loops run at once with `--seeds` (default: the number of cores).
    #[arg(help_heading = "Closed loop", long, requires = "seeds", value_parser = clap::value_parser!(u32).range(1..))]
    pub jobs: Option<u32>,
    /// Progress as one line per solve, also on a terminal; the analysis's warnings in full.
    #[arg(help_heading = "Output", short, long)]
    pub verbose: bool,
    /// No progress display and no warnings (errors are still shown).
    #[arg(help_heading = "Output", short, long)]
    pub quiet: bool,
}

/// An inclusive range of seeds, `A..B` with A ≤ B.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SeedRange {
    /// First seed.
    pub first: u64,
    /// Last seed (inclusive).
    pub last: u64,
}

impl FromStr for SeedRange {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("expected `A..B` with seeds A ≤ B (both included), got `{s}`");
        let (a, b) = s.split_once("..").ok_or_else(bad)?;
        let (first, last) = (
            a.parse::<u64>().map_err(|_| bad())?,
            b.parse::<u64>().map_err(|_| bad())?,
        );
        if first > last {
            return Err(bad());
        }
        Ok(Self { first, last })
    }
}

fn usage(err: &mut dyn Write, what: &str) -> io::Result<Exit> {
    writeln!(err, "error: {what}")?;
    Ok(Exit::Usage)
}

/// `command` is the command line, as shown in `report.html`.
pub(super) fn run(
    a: &SynthArgs,
    command: &str,
    r: &Renderer,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> io::Result<Exit> {
    if !(a.gap.is_finite() && a.gap >= 0.0) {
        return usage(
            err,
            &format!("`--gap {}` is not a non-negative number", a.gap),
        );
    }
    if let Some(t) = a.time_limit.filter(|t| !(t.is_finite() && *t > 0.0)) {
        return usage(
            err,
            &format!("`--time-limit {t}` is not a positive number of seconds"),
        );
    }
    if !(a.margin.is_finite() && a.margin >= 0.0) {
        return usage(
            err,
            &format!("`--margin {}` is not a non-negative number", a.margin),
        );
    }
    if a.solver == SolverArg::Highs && !cfg!(feature = "highs") {
        // A choice of the command line this build cannot honour: a usage error (2).
        let d = Diagnostic::error(
            codes::E0674_NO_HIGHS,
            "this `mtlc` was built without the HiGHS backend (`--solver highs`)",
        )
        .with_help("rebuild with `cargo build --features highs` or use `--solver bnb`");
        err.write_all(r.render(&d.into(), "", "").as_bytes())?;
        return Ok(Exit::Usage);
    }
    // `-q` drops the loader's warnings and notes, but not its errors.
    let mut held = Vec::new();
    let loaded = if a.quiet {
        load(&a.file, a.model.spec.as_deref(), a.verbose, r, &mut held)?
    } else {
        load(&a.file, a.model.spec.as_deref(), a.verbose, r, err)?
    };
    let loaded = match loaded {
        Ok(l) => l,
        Err(e) => {
            err.write_all(&held)?;
            return Ok(e);
        }
    };
    let encode = match a.model.encode_options(&loaded.analysed.mission, r, err)? {
        Ok(o) => o,
        Err(e) => return Ok(e),
    };
    let opts = SynthOptions {
        encode: EncodeOptions {
            margin: a.margin,
            ..encode
        },
        solver: match a.solver {
            SolverArg::Bnb => SolverKind::Bnb,
            SolverArg::Highs => SolverKind::Highs,
        },
        rel_gap: a.gap,
        node_limit: a.node_limit,
        // `seconds` admitted only values `limits::duration` converts.
        time_limit: a.time_limit.and_then(|t| crate::limits::duration(t).ok()),
        horizon: a.model.horizon,
        solver_log: a.solver_log,
        lns: !a.no_lns,
        warm_start: !a.no_warm_start,
    };
    if a.simulate {
        closed_loop(a, command, &loaded, opts, r, out, err)
    } else {
        open_loop(a, &loaded, &opts, r, out, err)
    }
}

/// `--time-limit`: seconds in [0, [`crate::limits::MAX_TIME_LIMIT_SECS`]].
fn seconds(s: &str) -> Result<f64, String> {
    let max = crate::limits::MAX_TIME_LIMIT_SECS;
    match s.parse::<f64>() {
        Ok(v) if crate::limits::duration(v).is_ok() => Ok(v),
        _ => Err(format!("expected seconds from 0 to {max:e}, got `{s}`")),
    }
}

/// `--gap`, `--margin`: a finite number ≥ 0.
fn non_negative(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("expected a finite number >= 0, got `{s}`")),
    }
}

/// `--steps`: a whole number in [1, [`crate::limits::MAX_STEPS`]].
fn steps(s: &str) -> Result<usize, String> {
    let max = crate::limits::MAX_STEPS;
    match s.parse::<u32>() {
        Ok(v) if (1..=max).contains(&v) => Ok(v as usize),
        _ => Err(format!(
            "expected a whole number from 1 to {max}, got `{s}`"
        )),
    }
}

/// The file that marks a directory as written by `mtlc --out` (only such a directory, or an
/// empty one, is replaced by a later run).
pub(super) const OUT_MARKER: &str = ".mtlc-out";

fn out_problem(what: String, help: &str) -> Diagnostic {
    Diagnostic::error(codes::E0675_WRITE_FAILED, what).with_help(help.to_owned())
}

/// Checks `--out DIR` before any work: it is not a file, it is missing, empty or an earlier
/// `--out` directory, and a directory can be created beside it (E0675 otherwise). Nothing is
/// left behind.
pub(super) fn prepare_out(dir: &Path) -> Result<(), Diagnostic> {
    OutDir::begin(dir).map(drop)
}

/// An `--out` directory being written: everything goes into a fresh directory beside the
/// target (`.NAME.mtlc-tmp-…`), and [`OutDir::commit`] swaps it into place with renames, so the
/// target holds either the earlier run's files or this run's, never a mix, and nothing is
/// written through a symbolic link (a link at the target is replaced, its destination kept).
/// Dropped uncommitted, the staging directory is removed.
pub(super) struct OutDir {
    target: PathBuf,
    staging: PathBuf,
    committed: bool,
}

impl OutDir {
    /// Checks `target` and creates the staging directory (with the marker) beside it.
    pub(super) fn begin(target: &Path) -> Result<OutDir, Diagnostic> {
        let shown = target.display();
        let help = "choose a new directory, an empty one or one an earlier `--out` wrote";
        let name = target
            .file_name()
            .ok_or_else(|| out_problem(format!("`--out {shown}` names no directory"), help))?
            .to_string_lossy()
            .into_owned();
        if let Ok(meta) = std::fs::metadata(target) {
            if !meta.is_dir() {
                return Err(out_problem(
                    format!("`--out {shown}` is a file, not a directory"),
                    "choose a directory (it is created if missing)",
                ));
            }
            let entries: Vec<_> = std::fs::read_dir(target)
                .map_err(|e| out_problem(format!("cannot read `{shown}`: {e}"), help))?
                .filter_map(Result::ok)
                .collect();
            let ours = entries.iter().any(|e| e.file_name() == OUT_MARKER);
            if !entries.is_empty() && !ours {
                return Err(out_problem(
                    format!("`--out {shown}` holds files that mtlc did not write"),
                    "mtlc replaces its `--out` directory as a whole: choose a new or empty directory, or remove this one",
                ));
            }
        }
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent).map_err(|e| {
            out_problem(
                format!("cannot create `{}`: {e}", parent.display()),
                "choose a writable `--out` directory",
            )
        })?;
        let staging = fresh(&parent, &name, "tmp").map_err(|e| {
            out_problem(
                format!("cannot write beside `{shown}`: {e}"),
                "choose a writable `--out` directory",
            )
        })?;
        let dir = OutDir {
            target: target.to_path_buf(),
            staging,
            committed: false,
        };
        std::fs::write(
            dir.staging.join(OUT_MARKER),
            "written by `mtlc --out`; the next run with this `--out` replaces the whole directory\n",
        )
        .map_err(|e| {
            out_problem(
                format!("cannot write beside `{shown}`: {e}"),
                "choose a writable `--out` directory",
            )
        })?;
        Ok(dir)
    }

    /// Where this run's files go until [`OutDir::commit`].
    pub(super) fn path(&self) -> &Path {
        &self.staging
    }

    /// Replaces the target by the staging directory: the target (if any) is renamed aside,
    /// the staging directory renamed into place, then the old one removed.
    pub(super) fn commit(mut self) -> Result<(), Diagnostic> {
        let fail = |e: std::io::Error| {
            out_problem(
                format!(
                    "cannot move the results into `{}`: {e}",
                    self.target.display()
                ),
                "check that the `--out` directory and its parent are writable",
            )
        };
        let old = if std::fs::symlink_metadata(&self.target).is_ok() {
            let name = self
                .target
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let parent = self
                .staging
                .parent()
                .map(Path::to_path_buf)
                .unwrap_or_default();
            let old = aside(&parent, &name);
            std::fs::rename(&self.target, &old).map_err(fail)?;
            Some(old)
        } else {
            None
        };
        if let Err(e) = std::fs::rename(&self.staging, &self.target) {
            if let Some(old) = &old {
                let _ = std::fs::rename(old, &self.target);
            }
            return Err(fail(e));
        }
        self.committed = true;
        if let Some(old) = old {
            // A symbolic link moved aside is removed itself, not its destination.
            if std::fs::symlink_metadata(&old).is_ok_and(|m| m.file_type().is_symlink()) {
                let _ = std::fs::remove_file(&old);
            } else {
                let _ = std::fs::remove_dir_all(&old);
            }
        }
        Ok(())
    }
}

impl Drop for OutDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
    }
}

/// A new directory `parent/.NAME.mtlc-KIND-PID-K` (the first K that does not exist yet).
fn fresh(parent: &Path, name: &str, kind: &str) -> std::io::Result<PathBuf> {
    let mut k = 0u32;
    loop {
        let p = parent.join(format!(".{name}.mtlc-{kind}-{}-{k}", std::process::id()));
        match std::fs::create_dir(&p) {
            Ok(()) => return Ok(p),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && k < 10_000 => k += 1,
            Err(e) => return Err(e),
        }
    }
}

/// A path `parent/.NAME.mtlc-old-PID-K` that does not exist yet.
fn aside(parent: &Path, name: &str) -> PathBuf {
    let mut k = 0u32;
    loop {
        let p = parent.join(format!(".{name}.mtlc-old-{}-{k}", std::process::id()));
        if std::fs::symlink_metadata(&p).is_err() {
            return p;
        }
        k += 1;
    }
}

/// Writes `files` (name, contents) into the fresh directory `dir`.
pub(super) fn write_files(dir: &Path, files: &[(&str, String)]) -> Result<(), Diagnostic> {
    for (name, text) in files {
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(|e| {
            Diagnostic::error(
                codes::E0675_WRITE_FAILED,
                format!("cannot write `{}`: {e}", path.display()),
            )
            .with_help("check that the disk is not full and the directory writable")
        })?;
    }
    Ok(())
}

/// Replaces `dir` by a directory holding exactly `files` (name, contents) and the marker:
/// every single-run `--out` goes through here ([`OutDir`]). Returns the paths written.
pub(super) fn write_out(dir: &Path, files: &[(&str, String)]) -> Result<Vec<PathBuf>, Diagnostic> {
    let staged = OutDir::begin(dir)?;
    write_files(staged.path(), files)?;
    staged.commit()?;
    Ok(files.iter().map(|(n, _)| dir.join(n)).collect())
}

/// Renders an `--out` problem and returns the usage-error status.
fn out_error(d: Diagnostic, l: &Loaded, r: &Renderer, err: &mut dyn Write) -> io::Result<Exit> {
    err.write_all(r.render(&d.into(), &l.src.name, &l.src.text).as_bytes())?;
    Ok(Exit::Usage)
}

fn open_loop(
    a: &SynthArgs,
    l: &Loaded,
    opts: &SynthOptions,
    r: &Renderer,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> io::Result<Exit> {
    if let Some(dir) = &a.out {
        if let Err(d) = prepare_out(dir) {
            return out_error(d, l, r, err);
        }
    }
    let live = (!a.quiet && io::stderr().is_terminal()).then(LiveSolve::new);
    let observe = |p: &crate::solve::Progress| {
        if let Some(line) = &live {
            line.observe(p);
        }
    };
    let planned = synth::plan_once_observed(&l.analysed, l.spec, opts, Some(&observe));
    if let Some(line) = &live {
        line.finish();
    }
    let rep = match planned {
        Ok(x) => x,
        Err(d) => return report(&d, &l.src, r, err),
    };
    err.write_all(
        r.render(&rep.diagnostics, &l.src.name, &l.src.text)
            .as_bytes(),
    )?;
    match a.format {
        ReportFormat::Text => out.write_all(rep.render_text().as_bytes())?,
        ReportFormat::Json => {
            let text = serde_json::to_string_pretty(&rep.to_json()).map_err(io::Error::other)?;
            writeln!(out, "{text}")?;
        }
    }
    let Some(plan) = &rep.plan else {
        return Ok(match rep.solve.verdict {
            SolveVerdict::Infeasible => Exit::Infeasible,
            _ => Exit::SolverFailure,
        });
    };
    if let Some(dir) = &a.out {
        match write_out(dir, &[("plan.csv", plan.trace.to_csv())]) {
            Ok(paths) => {
                for p in paths {
                    writeln!(err, "wrote `{}`", p.display())?;
                }
            }
            Err(d) => return report(&d.into(), &l.src, r, err),
        }
    }
    if !plan.satisfied {
        let d = synth::recheck_failure(&l.analysed.mission, &rep.spec, plan);
        err.write_all(r.render(&d.into(), &l.src.name, &l.src.text).as_bytes())?;
        return Ok(Exit::SolverFailure);
    }
    Ok(Exit::Valid)
}

/// The closed loop's setup for the command line's options.
fn loop_setup(
    a: &SynthArgs,
    l: &Loaded,
    opts: &SynthOptions,
) -> Result<sim::SimSetup, Diagnostics> {
    let mut setup = synth::closed_loop_setup(&l.analysed, opts)?;
    if let Some(s) = a.steps {
        setup.max_steps = s;
    }
    if let Some(s) = a.seed {
        setup.seed = s;
    }
    if let Some(k) = a.resolve_every {
        setup.resolve_every = Some(k as usize);
    }
    setup.termination = a.termination.0;
    setup.on_failure = match a.on_failure {
        OnFailureArg::Stop => FailurePolicy::Stop,
        OnFailureArg::Keep => FailurePolicy::KeepPreviousPlan,
    };
    Ok(setup)
}

/// A finished (or interrupted) run: its verdicts and every `--out` file.
pub(super) struct RunOutput {
    pub(super) result: sim::SimResult,
    pub(super) verdicts: SimulationReport,
    pub(super) files: Vec<(&'static str, String)>,
}

pub(super) fn run_output(
    l: &Loaded,
    command: &str,
    setup: &sim::SimSetup,
    result: sim::SimResult,
) -> Result<RunOutput, Diagnostics> {
    let verdicts = SimulationReport::new(&l.analysed, l.spec, &result)?;
    let regions = sim::plot_regions(&l.analysed.mission, setup.plane_axes);
    let mut files = result.files(&regions);
    files.push(("verdicts.json", verdicts.to_json()));
    let figures: Vec<(&str, String)> = files
        .iter()
        .filter(|(name, _)| name.ends_with(".svg"))
        .map(|(name, text)| (*name, text.clone()))
        .collect();
    let html = synth::report_html(&result, &verdicts, &figures, command);
    files.push(("report.html", html));
    Ok(RunOutput {
        result,
        verdicts,
        files,
    })
}

/// The exit status of a run: 130 when interrupted, 4 or 5 when it ended in a planner failure,
/// 5 when the simulation diverged (E0655: a state or a recorded value stopped being finite);
/// for a run that reached its end, 6 when every solve failed or the spec is not weakly
/// satisfied on the realised trajectory (`verdicts`), else 0.
pub(super) fn run_exit(result: &sim::SimResult, verdicts: &SimulationReport) -> Exit {
    match result.stop {
        StopReason::Interrupted { .. } => Exit::Interrupted,
        StopReason::Diverged { .. } => Exit::SolverFailure,
        StopReason::PlannerFailure { .. } => {
            let infeasible = result.solves.last().is_some_and(|s| {
                matches!(s.status, SolveStatus::Infeasible | SolveStatus::Violated)
            });
            if infeasible {
                Exit::Infeasible
            } else {
                Exit::SolverFailure
            }
        }
        _ if verdicts.solves > 0 && verdicts.failed_solves == verdicts.solves => Exit::Unmet,
        _ if !verdicts.weakly_satisfied => Exit::Unmet,
        _ => Exit::Valid,
    }
}

fn closed_loop(
    a: &SynthArgs,
    command: &str,
    l: &Loaded,
    opts: SynthOptions,
    r: &Renderer,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> io::Result<Exit> {
    if let Some(dir) = &a.out {
        if let Err(d) = prepare_out(dir) {
            return out_error(d, l, r, err);
        }
    }
    let setup = match loop_setup(a, l, &opts) {
        Ok(s) => s,
        Err(d) => return report(&d, &l.src, r, err),
    };
    let interrupt = Interrupt::install()?;
    if let Some(range) = a.seeds {
        return seeds::run(a, command, l, &opts, &setup, range, &interrupt, r, out, err);
    }
    let mode = Mode::choose(a.quiet, a.verbose, io::stderr().is_terminal());
    // On a terminal, a solve longer than a second shows its plan, bound and gap in the status
    // line as they move.
    let live = (mode == Mode::Status).then(LiveStatus::new);
    let observe = |p: &crate::solve::Progress| {
        if let Some(l) = &live {
            l.observe(p);
        }
    };
    let run = {
        let mut progress = Progress::new(mode, err, Some(&interrupt), String::new());
        let mut planner = MissionPlanner::new(&l.analysed, l.spec, opts);
        if let Some(l) = &live {
            progress = progress.with_live(l);
            planner = planner.with_observer(&observe);
        }
        let run = sim::run_observed(&setup, &mut planner, &mut progress);
        progress.finish();
        run
    };
    let result = match run {
        Ok(x) => x,
        Err(d) => return report(&d.into_iter().collect(), &l.src, r, err),
    };
    let output = match run_output(l, command, &setup, result) {
        Ok(o) => o,
        Err(d) => return report(&d, &l.src, r, err),
    };
    if !a.quiet {
        err.write_all(
            r.render(
                &output.result.diagnostics().into_iter().collect(),
                &l.src.name,
                &l.src.text,
            )
            .as_bytes(),
        )?;
    }
    match a.format {
        ReportFormat::Text => {
            out.write_all(output.result.summary_text().as_bytes())?;
            out.write_all(output.verdicts.render_text().as_bytes())?;
        }
        ReportFormat::Json => out.write_all(output.verdicts.to_json().as_bytes())?,
    }
    if let Some(dir) = &a.out {
        match write_out(dir, &output.files) {
            Ok(files) => {
                if !a.quiet {
                    writeln!(err, "wrote {} files into `{}`", files.len(), dir.display())?;
                }
            }
            Err(d) => return report(&d.into(), &l.src, r, err),
        }
    }
    Ok(run_exit(&output.result, &output.verdicts))
}
