//! `mtlc check FILE [--spec NAME] [--format text|json] [--trace CSV] [-q]`: parse, lower and
//! analyse a mission; with `--trace`, also check the recorded trace against its specs (the
//! verdicts first, then the analysis report).

use std::io::{self, Write};
use std::path::PathBuf;

use clap::{Args, ValueEnum};

use super::{Exit, Renderer, Source, TraceFile, failure, front, select_spec};
use crate::{analysis, semantics};

/// Arguments of `mtlc check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The mission file (`-` reads standard input).
    pub file: PathBuf,
    /// Check only this spec.
    #[arg(long)]
    pub spec: Option<String>,
    /// Output format of the report.
    #[arg(long, value_enum, default_value = "text")]
    pub format: ReportFormat,
    /// Check this recorded trace (CSV, see `docs/trace-format.md`) against the specs.
    #[arg(long)]
    pub trace: Option<PathBuf>,
    /// No warnings on standard error (errors are still shown).
    #[arg(short, long)]
    pub quiet: bool,
}

/// Output format of the `check` report.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ReportFormat {
    /// Human-readable tables.
    Text,
    /// One JSON document.
    Json,
}

pub(super) fn run(
    a: &CheckArgs,
    r: &Renderer,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> io::Result<Exit> {
    let src = match Source::read(&a.file, r, err)? {
        Ok(s) => s,
        Err(exit) => return Ok(exit),
    };
    let lowered = match front(&src.text) {
        Ok(l) => l,
        Err(d) => return invalid(a, &src, &d, r, out, err),
    };
    if !a.quiet {
        err.write_all(r.render(&lowered.warnings, &src.name, &src.text).as_bytes())?;
    }
    let mut warnings = lowered.warnings;
    let mut mission = lowered.mission;
    if let Some(name) = &a.spec {
        if let Err(d) = select_spec(&mut mission, name) {
            err.write_all(r.render(&d, &src.name, &src.text).as_bytes())?;
            return Ok(Exit::Usage);
        }
    }
    let analysed = match analysis::analyse(mission) {
        Ok(x) => x,
        Err(d) => return invalid(a, &src, &d, r, out, err),
    };
    if !a.quiet {
        err.write_all(
            r.render(&analysed.warnings, &src.name, &src.text)
                .as_bytes(),
        )?;
    }
    let m = &analysed.mission;
    let trace_report = match &a.trace {
        None => None,
        Some(path) => {
            let (file, trace) = match TraceFile::read(path, m, r, err)? {
                Ok(t) => t,
                Err(exit) => return Ok(exit),
            };
            match semantics::check_trace(m, &trace, None) {
                Ok(rep) => Some(rep),
                Err(d) => return file.report(&d, r, err),
            }
        }
    };
    let specs: Vec<&str> = m.specs.iter().map(|s| s.name.value.as_str()).collect();
    match a.format {
        ReportFormat::Text => {
            // The verdicts lead: they are the answer to `check --trace`, the analysis follows.
            if let Some(t) = &trace_report {
                out.write_all(t.render_text().as_bytes())?;
            }
            writeln!(out, "`{}` is valid", src.name)?;
            if let Some(relay) = &m.relay {
                writeln!(
                    out,
                    "  relay: {} states, {} inputs, {} outputs",
                    relay.model.n_states(),
                    relay.model.n_inputs(),
                    relay.model.n_outputs()
                )?;
            }
            let explorers: Vec<&str> = m.explorers.iter().map(|e| e.name.value.as_str()).collect();
            let regions: Vec<&str> = m.regions.iter().map(|x| x.name.value.as_str()).collect();
            let signals: Vec<&str> = m.signals.iter().map(|x| x.name.value.as_str()).collect();
            for (title, list) in [
                ("explorers", explorers),
                ("signals", signals),
                ("regions", regions),
                ("specs", specs),
            ] {
                if !list.is_empty() {
                    writeln!(out, "  {title}: {}", list.join(", "))?;
                }
            }
            out.write_all(analysed.report.render_text().as_bytes())?;
        }
        ReportFormat::Json => {
            warnings.extend(analysed.warnings.clone());
            let mut doc = serde_json::json!({
                "file": src.name,
                "valid": true,
                "specs": specs,
                "report": analysed.report,
                "diagnostics": super::render::json_values(&warnings, &src.name, &src.text),
            });
            if let (Some(t), Some(obj)) = (&trace_report, doc.as_object_mut()) {
                obj.insert(
                    "trace".to_owned(),
                    serde_json::to_value(t).map_err(io::Error::other)?,
                );
            }
            let text = serde_json::to_string_pretty(&doc).map_err(io::Error::other)?;
            writeln!(out, "{text}")?;
        }
    }
    Ok(Exit::Valid)
}

/// An invalid mission: its diagnostics on standard error, and with `--format json` also a JSON
/// document `{"file", "valid": false, "diagnostics": [..]}` on standard output (the objects of
/// `--error-format json`), so a script reading the report always gets one document.
fn invalid(
    a: &CheckArgs,
    src: &Source,
    d: &crate::diag::Diagnostics,
    r: &Renderer,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> io::Result<Exit> {
    err.write_all(r.render(d, &src.name, &src.text).as_bytes())?;
    if a.format == ReportFormat::Json {
        let doc = serde_json::json!({
            "file": src.name,
            "valid": false,
            "diagnostics": super::render::json_values(d, &src.name, &src.text),
        });
        let text = serde_json::to_string_pretty(&doc).map_err(io::Error::other)?;
        writeln!(out, "{text}")?;
    }
    Ok(failure(d))
}
