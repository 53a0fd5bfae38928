//! `mtlc synth FILE [options]`: plan the relay open loop at ℓ = 0, or run the closed loop with
//! `--simulate`.
//!
//! Consumes: a mission file and the options below. Produces: the plan report (text or JSON) on
//! standard output, diagnostics on standard error, and with `--out DIR` the plan as `plan.csv`
//! (trace format) or the closed loop's `trace.csv`, `solves.csv`, `summary.json`, `summary.txt`,
//! `verdicts.json` and four SVG figures. Exit 4: no plan exists (infeasible); exit 5: the solver
//! stopped without a plan (limits, numerical trouble, HiGHS unavailable).

use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::time::Duration;

use clap::{Args, ValueEnum};

use super::check::ReportFormat;
use super::emit::{Loaded, ModelArgs, load, report};
use super::{Exit, Renderer};
use crate::diag::{Diagnostic, codes};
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
    #[arg(long, default_value_t = DEFAULT_REL_GAP)]
    pub gap: f64,
    /// Wall-clock limit of each solve, in seconds.
    #[arg(long, default_value_t = DEFAULT_TIME_LIMIT_SECS)]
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
    #[arg(long, default_value_t = PLAN_MARGIN)]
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
    /// Step limit of the closed loop (default: the mission's `max_steps`, else 1000).
    #[arg(long, requires = "simulate")]
    pub steps: Option<usize>,
    /// Termination rule of the closed loop: `paper` or `settled:K`.
    #[arg(long, default_value = "paper", requires = "simulate")]
    pub termination: TerminationArg,
    /// What the closed loop does when a solve fails.
    #[arg(long, value_enum, default_value = "stop", requires = "simulate")]
    pub on_failure: OnFailureArg,
}

fn usage(err: &mut dyn Write, what: &str) -> io::Result<Exit> {
    writeln!(err, "error: {what}")?;
    Ok(Exit::Usage)
}

pub(super) fn run(
    a: &SynthArgs,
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
    let loaded = match load(&a.file, a.model.spec.as_deref(), r, err)? {
        Ok(l) => l,
        Err(e) => return Ok(e),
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
        time_limit: Some(Duration::from_secs_f64(a.time_limit)),
        horizon: a.model.horizon,
        solver_log: a.solver_log,
        lns: !a.no_lns,
        warm_start: !a.no_warm_start,
    };
    if a.simulate {
        closed_loop(a, &loaded, opts, r, out, err)
    } else {
        open_loop(a, &loaded, &opts, r, out, err)
    }
}

fn write_file(path: &Path, text: &str) -> Result<(), Diagnostic> {
    std::fs::write(path, text).map_err(|e| {
        Diagnostic::error(
            codes::E0675_WRITE_FAILED,
            format!("cannot write `{}`: {e}", path.display()),
        )
        .with_help("check that the directory exists and is writable")
    })
}

fn create_dir(dir: &Path) -> Result<(), Diagnostic> {
    std::fs::create_dir_all(dir).map_err(|e| {
        Diagnostic::error(
            codes::E0675_WRITE_FAILED,
            format!("cannot create `{}`: {e}", dir.display()),
        )
        .with_help("choose a writable `--out` directory")
    })
}

fn open_loop(
    a: &SynthArgs,
    l: &Loaded,
    opts: &SynthOptions,
    r: &Renderer,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> io::Result<Exit> {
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
        let written = create_dir(dir).and_then(|()| {
            let path = dir.join("plan.csv");
            write_file(&path, &plan.trace.to_csv()).map(|()| path)
        });
        match written {
            Ok(path) => writeln!(err, "wrote `{}`", path.display())?,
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

fn closed_loop(
    a: &SynthArgs,
    l: &Loaded,
    opts: SynthOptions,
    r: &Renderer,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> io::Result<Exit> {
    let an = &l.analysed;
    let m = &an.mission;
    let mut setup = match synth::closed_loop_setup(an, &opts) {
        Ok(s) => s,
        Err(d) => return report(&d, &l.src, r, err),
    };
    if let Some(s) = a.steps {
        setup.max_steps = s;
    }
    setup.termination = a.termination.0;
    setup.on_failure = match a.on_failure {
        OnFailureArg::Stop => FailurePolicy::Stop,
        OnFailureArg::Keep => FailurePolicy::KeepPreviousPlan,
    };
    setup.progress = true;
    let mut planner = MissionPlanner::new(an, l.spec, opts);
    let result = match sim::run(&setup, &mut planner) {
        Ok(x) => x,
        Err(d) => return report(&d.into_iter().collect(), &l.src, r, err),
    };
    let verdicts = match SimulationReport::new(an, l.spec, &result) {
        Ok(v) => v,
        Err(d) => return report(&d, &l.src, r, err),
    };
    err.write_all(
        r.render(
            &result.diagnostics().into_iter().collect(),
            &l.src.name,
            &l.src.text,
        )
        .as_bytes(),
    )?;
    match a.format {
        ReportFormat::Text => {
            out.write_all(result.summary_text().as_bytes())?;
            out.write_all(verdicts.render_text().as_bytes())?;
        }
        ReportFormat::Json => out.write_all(verdicts.to_json().as_bytes())?,
    }
    if let Some(dir) = &a.out {
        let regions = sim::plot_regions(m, setup.plane_axes);
        let written = create_dir(dir)
            .and_then(|()| result.write_all(dir, &regions))
            .and_then(|mut files| {
                let path = dir.join("verdicts.json");
                write_file(&path, &verdicts.to_json()).map(|()| {
                    files.push(path);
                    files
                })
            });
        match written {
            Ok(files) => writeln!(err, "wrote {} files into `{}`", files.len(), dir.display())?,
            Err(d) => return report(&d.into(), &l.src, r, err),
        }
    }
    if let StopReason::PlannerFailure { .. } = result.stop {
        let infeasible = result
            .solves
            .last()
            .is_some_and(|s| s.status == "infeasible" || s.status == "violated");
        return Ok(if infeasible {
            Exit::Infeasible
        } else {
            Exit::SolverFailure
        });
    }
    Ok(Exit::Valid)
}
