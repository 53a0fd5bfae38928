//! `mtlc emit FILE [--spec NAME] [--at L --trace CSV] [-N STEPS] --format text|lp|mps|json`:
//! write the encoded mixed-integer model of a spec.
//!
//! Consumes: a mission file, optionally a recorded trace and a step. Produces: the model on
//! standard output and a one-line size summary on standard error. The encoder options
//! (`--norm`, `--distance`, `--encoding`, `-N`) are shared with `mtlc synth` ([`ModelArgs`]).

use std::io::{self, Write};
use std::path::PathBuf;
use std::str::FromStr;

use clap::{Args, ValueEnum};

use super::{Exit, Renderer, Source, TraceFile, failure, front, select_spec};
use crate::analysis::{self, Analysed};
use crate::diag::Diagnostics;
use crate::ir::SpecId;
use crate::ir::{self, Objective, Term};
use crate::milp::encode::{
    DistanceEncoding, EncodeOptions, Encoded, Encoding, MarginScope, Norm, PLAN_MARGIN,
};
use crate::milp::{json, lp, mps, print};
use crate::synth::{self, DEFAULT_FACETS, SynthOptions};

/// The norm of the effort objective.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum NormArg {
    /// Σ‖u‖₁ (linear).
    #[value(name = "1")]
    One,
    /// Σ‖u‖₂ (second-order cones).
    #[value(name = "2")]
    Two,
    /// Σ‖u‖∞ (linear).
    #[value(name = "inf")]
    Inf,
}

/// How distance atoms are encoded: `cone` or `polyhedral:K`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DistanceArg(pub DistanceEncoding);

impl FromStr for DistanceArg {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        if s == "cone" {
            return Ok(Self(DistanceEncoding::Cone));
        }
        if s == "polyhedral" {
            return Ok(Self(DistanceEncoding::Polyhedral(DEFAULT_FACETS)));
        }
        let k = s
            .strip_prefix("polyhedral:")
            .and_then(|k| k.parse::<u32>().ok())
            .ok_or_else(|| format!("expected `cone` or `polyhedral:K`, got `{s}`"))?;
        Ok(Self(DistanceEncoding::Polyhedral(k)))
    }
}

/// Which encoding of disjunctions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum EncodingArg {
    /// One binary per predicate literal.
    Standard,
    /// ⌈log₂ k⌉ binaries per k-way disjunction.
    Compact,
}

/// Encoder options shared by `emit` and `synth`.
#[derive(Debug, Args)]
#[command(next_help_heading = "Model")]
pub struct ModelArgs {
    /// Encode (and plan) this spec; default: the first spec of the file.
    #[arg(long)]
    pub spec: Option<String>,
    /// Horizon N in steps, at most 10000 (default: the mission's `N`).
    #[arg(short = 'N', long = "horizon",
          value_parser = clap::value_parser!(u32).range(1..=i64::from(crate::limits::MAX_HORIZON)))]
    pub horizon: Option<u32>,
    /// Minimise the effort Σ‖u‖ in this norm (short for `--objective "minimize effort(NORM)"`;
    /// default: the mission's `objective`, else 1).
    #[arg(long, value_enum, conflicts_with = "objective")]
    pub norm: Option<NormArg>,
    /// The objective, written as in an `objective` declaration without the keyword, e.g.
    /// `"minimize 0.1 * quadratic(Q = diag [0, 0, 1, 1], R = diag [1, 1]) - robustness"`;
    /// replaces the mission's.
    #[arg(long)]
    pub objective: Option<String>,
    /// A robustness floor, written as in a `require` declaration, e.g. `"robustness >= 0.1"`;
    /// replaces the mission's.
    #[arg(long)]
    pub require: Option<String>,
    /// Distance atoms: `cone` or `polyhedral:K` (default: `polyhedral:16`, `cone` when the
    /// objective has a 2-norm effort).
    #[arg(long)]
    pub distance: Option<DistanceArg>,
    /// Encoding of disjunctions.
    #[arg(long, value_enum, default_value = "standard")]
    pub encoding: EncodingArg,
    /// Which literals the planning margin tightens: `all`, or `complements` (negated atoms
    /// only; required atoms exact, for missions whose required regions meet in a point, such as
    /// `specs/paper3d.mtl`).
    #[arg(long, value_enum, default_value = "all")]
    pub margin_on: MarginOnArg,
}

/// Which literals the planning margin tightens (`EncodeOptions::margin_scope`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MarginOnArg {
    /// Every predicate row and distance cone.
    All,
    /// Only the literals of negated atoms.
    Complements,
}

impl ModelArgs {
    /// The objective: `--norm`, else `--objective`/`--require` over the mission's declaration,
    /// else the declaration, else Σ‖u‖₁. An error in an option is rendered against the option's
    /// text.
    pub fn objective(
        &self,
        mission: &ir::Mission,
        r: &Renderer,
        err: &mut dyn Write,
    ) -> io::Result<Result<Objective, Exit>> {
        let declared = mission.objective.clone();
        let declared = match self.norm {
            Some(n) => {
                let norm = match n {
                    NormArg::One => Norm::L1,
                    NormArg::Two => Norm::L2,
                    NormArg::Inf => Norm::LInf,
                };
                let floor = declared.and_then(|o| o.value.floor);
                Some(ir::Spanned::new(
                    Objective {
                        floor,
                        ..Objective::effort(norm)
                    },
                    crate::diag::Span::default(),
                ))
            }
            None => declared,
        };
        let obj_src = self
            .objective
            .as_deref()
            .map(crate::lower::objective_source);
        let req_src = self.require.as_deref().map(crate::lower::require_source);
        match crate::lower::override_objective(
            mission,
            declared.as_ref(),
            obj_src.as_deref(),
            req_src.as_deref(),
        ) {
            Ok(o) => Ok(Ok(
                o.map_or_else(|| Objective::effort(Norm::L1), |o| o.value)
            )),
            Err((from_objective, d)) => {
                let (name, text) = if from_objective {
                    ("--objective", obj_src.unwrap_or_default())
                } else {
                    ("--require", req_src.unwrap_or_default())
                };
                err.write_all(r.render(&d, name, &text).as_bytes())?;
                Ok(Err(failure(&d)))
            }
        }
    }

    /// The encoder options these arguments choose for `mission` (see [`ModelArgs::objective`]).
    pub fn encode_options(
        &self,
        mission: &ir::Mission,
        r: &Renderer,
        err: &mut dyn Write,
    ) -> io::Result<Result<EncodeOptions, Exit>> {
        let objective = match self.objective(mission, r, err)? {
            Ok(o) => o,
            Err(e) => return Ok(Err(e)),
        };
        let cones = objective
            .terms
            .iter()
            .any(|t| matches!(t.term, Term::Effort { norm: Norm::L2, .. }));
        let distance = self.distance.map_or(
            if cones {
                DistanceEncoding::Cone
            } else {
                DistanceEncoding::Polyhedral(DEFAULT_FACETS)
            },
            |d| d.0,
        );
        Ok(Ok(EncodeOptions {
            objective: Some(objective),
            distance,
            encoding: match self.encoding {
                EncodingArg::Standard => Encoding::Standard,
                EncodingArg::Compact => Encoding::Compact,
            },
            margin: PLAN_MARGIN,
            margin_scope: match self.margin_on {
                MarginOnArg::All => MarginScope::All,
                MarginOnArg::Complements => MarginScope::Complements,
            },
        }))
    }
}

/// Output format of `emit`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ModelFormat {
    /// Readable text with row families and origins.
    Text,
    /// CPLEX LP (linear models only).
    Lp,
    /// Free MPS (linear models only).
    Mps,
    /// JSON.
    Json,
}

/// Arguments of `mtlc emit`.
#[derive(Debug, Args)]
pub struct EmitArgs {
    /// The mission file (`-` reads standard input).
    pub file: PathBuf,
    /// Encoder options.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Encode at step L (needs `--trace` with at least L + 1 rows).
    #[arg(long, requires = "trace")]
    pub at: Option<usize>,
    /// The recorded history (trace CSV) for `--at`.
    #[arg(long)]
    pub trace: Option<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value = "text")]
    pub format: ModelFormat,
    /// No warnings, notes or model summary on standard error (errors are still shown).
    #[arg(short, long)]
    pub quiet: bool,
}

/// A mission read, lowered and analysed, with the chosen spec.
pub(super) struct Loaded {
    pub(super) src: Source,
    pub(super) analysed: Analysed,
    pub(super) spec: SpecId,
}

/// Reads, lowers, selects the spec (the first one when `spec` is `None`, said on `err`) and
/// analyses; on failure the diagnostics are rendered and the exit status returned. The
/// analysis's warnings (the theory's conditions, which `mtlc check` reports) are one line per
/// code unless `detail`.
pub(super) fn load(
    file: &std::path::Path,
    spec: Option<&str>,
    detail: bool,
    r: &Renderer,
    err: &mut dyn Write,
) -> io::Result<Result<Loaded, Exit>> {
    let src = match Source::read(file, r, err)? {
        Ok(s) => s,
        Err(e) => return Ok(Err(e)),
    };
    let lowered = match front(&src.text) {
        Ok(l) => l,
        Err(d) => {
            err.write_all(r.render(&d, &src.name, &src.text).as_bytes())?;
            return Ok(Err(failure(&d)));
        }
    };
    err.write_all(r.render(&lowered.warnings, &src.name, &src.text).as_bytes())?;
    let mut mission = lowered.mission;
    let name = match spec {
        Some(n) => n.to_owned(),
        None => {
            let Some(first) = mission.specs.first() else {
                writeln!(err, "error: `{}` declares no spec to plan", src.name)?;
                return Ok(Err(Exit::Invalid));
            };
            let first = first.name.value.clone();
            if mission.specs.len() > 1 {
                writeln!(
                    err,
                    "note: `{}` declares {} specs; using the first, `{first}` (choose with `--spec`)",
                    src.name,
                    mission.specs.len()
                )?;
            }
            first
        }
    };
    if let Err(d) = select_spec(&mut mission, &name) {
        err.write_all(r.render(&d, &src.name, &src.text).as_bytes())?;
        return Ok(Err(Exit::Usage));
    }
    let analysed = match analysis::analyse(mission) {
        Ok(x) => x,
        Err(d) => {
            err.write_all(r.render(&d, &src.name, &src.text).as_bytes())?;
            return Ok(Err(failure(&d)));
        }
    };
    let warnings = if detail {
        r.render(&analysed.warnings, &src.name, &src.text)
    } else {
        let check = format!("mtlc check {}", src.name);
        r.render_summary(&analysed.warnings, &src.name, &src.text, &check)
    };
    err.write_all(warnings.as_bytes())?;
    Ok(Ok(Loaded {
        src,
        analysed,
        spec: SpecId::from_index(0),
    }))
}

/// Renders `d` against the mission source and returns the failure status.
pub(super) fn report(
    d: &Diagnostics,
    src: &Source,
    r: &Renderer,
    err: &mut dyn Write,
) -> io::Result<Exit> {
    err.write_all(r.render(d, &src.name, &src.text).as_bytes())?;
    Ok(failure(d))
}

/// The model `a` asks for: the mission read, lowered and analysed, its spec encoded at step
/// `--at` (default 0) with the encoder options of [`ModelArgs`] — what `mtlc synth` solves at
/// that step. On failure the diagnostics are rendered on `err` and the exit status returned.
pub(super) fn model(
    a: &EmitArgs,
    r: &Renderer,
    err: &mut dyn Write,
) -> io::Result<Result<(Encoded, Source), Exit>> {
    // `-q` drops the loader's warnings and notes, but not its errors.
    let mut held = Vec::new();
    let loaded = if a.quiet {
        load(&a.file, a.model.spec.as_deref(), false, r, &mut held)?
    } else {
        load(&a.file, a.model.spec.as_deref(), false, r, err)?
    };
    let loaded = match loaded {
        Ok(l) => l,
        Err(e) => {
            err.write_all(&held)?;
            return Ok(Err(e));
        }
    };
    let encode = match a.model.encode_options(&loaded.analysed.mission, r, err)? {
        Ok(o) => o,
        Err(e) => return Ok(Err(e)),
    };
    let opts = SynthOptions {
        encode,
        horizon: a.model.horizon,
        ..SynthOptions::default()
    };
    let Loaded {
        src,
        analysed,
        spec,
    } = loaded;
    let n = match synth::horizon(&analysed.mission, &opts) {
        Ok(n) => n,
        Err(d) => return report(&d.into(), &src, r, err).map(Err),
    };
    let situation = match &a.trace {
        Some(path) => {
            let (file, trace) = match TraceFile::read(path, &analysed.mission, r, err)? {
                Ok(t) => t,
                Err(e) => return Ok(Err(e)),
            };
            match synth::situation_at(&analysed, &trace, a.at.unwrap_or(0), n) {
                Ok(s) => s,
                Err(d) => return file.report(&d, r, err).map(Err),
            }
        }
        None => match synth::initial_state(&analysed, n) {
            Ok(s) => s,
            Err(d) => return report(&d, &src, r, err).map(Err),
        },
    };
    match synth::encode_at(&analysed, spec, &situation, n, &opts.encode) {
        Ok(e) => Ok(Ok((e, src))),
        Err(d) => report(&d, &src, r, err).map(Err),
    }
}

pub(super) fn run(
    a: &EmitArgs,
    r: &Renderer,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> io::Result<Exit> {
    let (enc, src) = match model(a, r, err)? {
        Ok(m) => m,
        Err(e) => return Ok(e),
    };
    let text = match a.format {
        ModelFormat::Text => Ok(print::to_text(&enc.model)),
        ModelFormat::Lp => lp::to_lp(&enc.model),
        ModelFormat::Mps => mps::to_mps(&enc.model, "mtlc"),
        ModelFormat::Json => json::to_json(&enc.model),
    };
    match text {
        Ok(t) => {
            out.write_all(t.as_bytes())?;
            if !a.quiet {
                writeln!(err, "model: {}", synth::model_summary(&enc.model))?;
            }
            Ok(Exit::Valid)
        }
        Err(d) => report(&d.into(), &src, r, err),
    }
}
