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
use super::progress::{Mode, Progress};
use super::{Exit, Renderer, seeds};
use crate::diag::{Diagnostic, Diagnostics, codes};
use crate::milp::encode::{EncodeOptions, PLAN_MARGIN};
use crate::sim::{self, FailurePolicy, StopReason, Termination};
use crate::synth::{
    self, DEFAULT_REL_GAP, DEFAULT_TIME_LIMIT_SECS, MissionPlanner, SimulationReport, SolveVerdict,
    SolverKind, SynthOptions,
};

/// The solver.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SolverArg {
    /// The built-in branch-and-bound on Clarabel relaxations.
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
    /// The mission file.
    pub file: PathBuf,
    /// Encoder options.
    #[command(flatten)]
    pub model: ModelArgs,
    /// The solver.
    #[arg(long, value_enum, default_value = "bnb")]
    pub solver: SolverArg,
    /// Relative optimality gap at which a solve stops.
    #[arg(long, default_value_t = DEFAULT_REL_GAP, value_parser = non_negative)]
    pub gap: f64,
    /// Wall-clock limit of each solve, in seconds (at most 1e7).
    #[arg(long, default_value_t = DEFAULT_TIME_LIMIT_SECS, value_parser = seconds)]
    pub time_limit: f64,
    /// Progress of the built-in solver on stderr: 1 a summary per solve, 2 also every improved
    /// plan, 3 also every node.
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u8).range(0..=3))]
    pub solver_log: u8,
    /// Turn off the built-in solver's neighbourhood search (for comparisons).
    #[arg(long)]
    pub no_lns: bool,
    /// Closed loop: start each solve cold instead of from the shifted previous plan.
    #[arg(long, requires = "simulate")]
    pub no_warm_start: bool,
    /// Relative margin by which planned predicates are tightened (`EncodeOptions::margin`).
    #[arg(long, default_value_t = PLAN_MARGIN, value_parser = non_negative)]
    pub margin: f64,
    /// Write the plan (or the closed loop's results) into this directory.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Output format of the report.
    #[arg(long, value_enum, default_value = "text")]
    pub format: ReportFormat,
    /// Run the closed loop (Algorithm 1) instead of one open-loop plan.
    #[arg(long)]
    pub simulate: bool,
    /// Step limit of the closed loop, at most 1000000 (default: the mission's `max_steps`, else
    /// 1000).
    #[arg(long, requires = "simulate", value_parser = steps)]
    pub steps: Option<usize>,
    /// Termination rule of the closed loop: `paper` or `settled:K`.
    #[arg(long, default_value = "paper", requires = "simulate")]
    pub termination: TerminationArg,
    /// What the closed loop does when a solve fails.
    #[arg(long, value_enum, default_value = "stop", requires = "simulate")]
    pub on_failure: OnFailureArg,
    /// Re-solve at least every K steps (default: 1 for a mission without explorers, else only
    /// when Algorithm 1 re-solves).
    #[arg(long, value_name = "K", requires = "simulate", value_parser = clap::value_parser!(u32).range(1..))]
    pub resolve_every: Option<u32>,
    /// Disturbance seed of the closed loop (default: the mission's `seed`, else 0).
    #[arg(long, requires = "simulate", conflicts_with = "seeds")]
    pub seed: Option<u64>,
    /// One closed loop per seed of the inclusive range `A..B`, in parallel, each written into
    /// `--out DIR/seed-S/`, with one summary table of all of them.
    #[arg(long, value_name = "A..B", requires_all = ["simulate", "out"])]
    pub seeds: Option<SeedRange>,
    /// Closed loops run at once with `--seeds` (default: the number of cores).
    #[arg(long, requires = "seeds", value_parser = clap::value_parser!(u32).range(1..))]
    pub jobs: Option<u32>,
    /// Progress as one line per solve, also on a terminal.
    #[arg(short, long)]
    pub verbose: bool,
    /// No progress display and no warnings (errors are still shown).
    #[arg(short, long)]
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
    if !(a.time_limit.is_finite() && a.time_limit > 0.0) {
        return usage(
            err,
            &format!(
                "`--time-limit {}` is not a positive number of seconds",
                a.time_limit
            ),
        );
    }
    if !(a.margin.is_finite() && a.margin >= 0.0) {
        return usage(
            err,
            &format!("`--margin {}` is not a non-negative number", a.margin),
        );
    }
    // `-q` drops the loader's warnings and notes, but not its errors.
    let mut held = Vec::new();
    let loaded = if a.quiet {
        load(&a.file, a.model.spec.as_deref(), r, &mut held)?
    } else {
        load(&a.file, a.model.spec.as_deref(), r, err)?
    };
    let loaded = match loaded {
        Ok(l) => l,
        Err(e) => {
            err.write_all(&held)?;
            return Ok(e);
        }
    };
    let opts = SynthOptions {
        encode: EncodeOptions {
            margin: a.margin,
            ..a.model.encode_options()
        },
        solver: match a.solver {
            SolverArg::Bnb => SolverKind::Bnb,
            SolverArg::Highs => SolverKind::Highs,
        },
        rel_gap: a.gap,
        // `seconds` admitted only values `limits::duration` converts.
        time_limit: crate::limits::duration(a.time_limit).ok(),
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

/// Checks `--out DIR` before any work: creates it if missing, and fails (E0675) when it is a
/// file or not writable.
pub(super) fn prepare_out(dir: &Path) -> Result<(), Diagnostic> {
    let fail = |what: String, help: &str| {
        Diagnostic::error(codes::E0675_WRITE_FAILED, what).with_help(help.to_owned())
    };
    if dir.exists() && !dir.is_dir() {
        return Err(fail(
            format!("`--out {}` is a file, not a directory", dir.display()),
            "choose a directory (it is created if missing)",
        ));
    }
    std::fs::create_dir_all(dir).map_err(|e| {
        fail(
            format!("cannot create `{}`: {e}", dir.display()),
            "choose a writable `--out` directory",
        )
    })?;
    let probe = dir.join(format!(".mtlc-write-test-{}", std::process::id()));
    std::fs::write(&probe, b"")
        .and_then(|()| std::fs::remove_file(&probe))
        .map_err(|e| {
            fail(
                format!("cannot write into `{}`: {e}", dir.display()),
                "choose a writable `--out` directory",
            )
        })
}

/// Writes `files` (name, contents) into `dir` (already prepared): every `--out` file goes
/// through here.
pub(super) fn write_out(dir: &Path, files: &[(&str, String)]) -> Result<Vec<PathBuf>, Diagnostic> {
    let mut written = Vec::with_capacity(files.len());
    for (name, text) in files {
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(|e| {
            Diagnostic::error(
                codes::E0675_WRITE_FAILED,
                format!("cannot write `{}`: {e}", path.display()),
            )
            .with_help("check that the directory exists and is writable")
        })?;
        written.push(path);
    }
    Ok(written)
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
    let rep = match synth::plan_once(&l.analysed, l.spec, opts) {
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
        writeln!(
            err,
            "error: the plan does not weakly satisfy `{}` when re-checked (a bug in mtlc, please report it)",
            rep.spec
        )?;
        return Ok(Exit::Internal);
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
/// 5 when the simulation diverged (E0655: a state or a recorded value stopped being finite).
pub(super) fn run_exit(result: &sim::SimResult) -> Exit {
    match result.stop {
        StopReason::Interrupted { .. } => Exit::Interrupted,
        StopReason::Diverged { .. } => Exit::SolverFailure,
        StopReason::PlannerFailure { .. } => {
            let infeasible = result
                .solves
                .last()
                .is_some_and(|s| s.status == "infeasible" || s.status == "violated");
            if infeasible {
                Exit::Infeasible
            } else {
                Exit::SolverFailure
            }
        }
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
    let run = {
        let mut progress = Progress::new(mode, err, Some(&interrupt), String::new());
        let mut planner = MissionPlanner::new(&l.analysed, l.spec, opts);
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
    Ok(run_exit(&output.result))
}
