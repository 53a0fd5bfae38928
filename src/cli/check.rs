//! `mtlc check FILE [--spec NAME] [--format text|json] [--trace CSV [--signal OUT.csv
//! [--signal-of NAME]..]] [-q]`: parse, lower and analyse a mission; with `--trace`, also check
//! the recorded trace against its specs (the verdicts first, then the analysis report); with
//! `--signal`, also write the verdicts and robustness at every sample
//! ([`crate::semantics::signal`]) to a CSV file, replaced atomically.

use std::io::{self, Write};
use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};

use super::{Exit, Renderer, Source, TraceFile, failure, front, select_spec};
use crate::diag::{Diagnostic, Diagnostics, codes};
use crate::ir::Spec;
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
    /// With `--trace`: write the strong and weak verdicts and the robustness pair of every
    /// checked spec at every sample to this CSV file (replaced atomically; see `docs/cli.md`).
    #[arg(long, value_name = "FILE", requires = "trace")]
    pub signal: Option<PathBuf>,
    /// With `--signal`: also the signal of a sub-formula: a `let` name, `NAME.K` for the K-th
    /// top-level conjunct of a checked spec or `let` (from 1), or `K` when one spec is checked.
    /// Repeatable.
    #[arg(long = "signal-of", value_name = "NAME", requires = "signal")]
    pub signal_of: Vec<String>,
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
    let checked: Vec<&Spec> = m.specs.iter().collect();
    let targets = match semantics::signal::targets(m, &checked, &a.signal_of) {
        Ok(t) => t,
        Err((i, d)) => {
            let text = a.signal_of.get(i).map_or("", String::as_str);
            err.write_all(r.render(&d.into(), "--signal-of", text).as_bytes())?;
            return Ok(Exit::Usage);
        }
    };
    let trace_report = match &a.trace {
        None => None,
        Some(path) => {
            let (file, trace) = match TraceFile::read(path, m, r, err)? {
                Ok(t) => t,
                Err(exit) => return Ok(exit),
            };
            let checked = trace.samples(m).and_then(|samples| {
                let report =
                    semantics::check::check_samples(m, &samples, Some(trace.time()), &checked)?;
                Ok((samples, report))
            });
            let (samples, report) = match checked {
                Ok(x) => x,
                Err(d) => return file.report(&d, r, err),
            };
            if let Some(out_path) = &a.signal {
                let written = semantics::signal::signals(m, &samples, targets)
                    .map_err(Diagnostics::from)
                    .and_then(|table| {
                        write_atomically(out_path, |w| table.write_csv(trace.time(), w))
                            .map(|()| table.targets.len())
                    });
                match written {
                    Ok(n) if !a.quiet => writeln!(
                        err,
                        "signal: {n} formula{} at {} samples written to `{}`",
                        if n == 1 { "" } else { "s" },
                        samples.len(),
                        out_path.display()
                    )?,
                    Ok(_) => {}
                    Err(d) => {
                        let shown = out_path.display().to_string();
                        err.write_all(r.render(&d, &shown, "").as_bytes())?;
                        return Ok(failure(&d));
                    }
                }
            }
            Some(report)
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

/// Writes `path` through `write`: into a fresh file beside it (`.NAME.mtlc-tmp-PID-K`), then
/// renamed over it, so `path` holds either its old contents or the whole new file, never a part;
/// a symbolic link at `path` is replaced, not written through. E0512 on failure, with nothing
/// left behind.
fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), Diagnostics> {
    let fail = |e: io::Error| {
        Diagnostics::from(
            Diagnostic::error(
                codes::E0512_SIGNAL_WRITE,
                format!("cannot write the signal file `{}`: {e}", path.display()),
            )
            .with_help("name a file in an existing, writable directory"),
        )
    };
    let name = path
        .file_name()
        .ok_or_else(|| fail(io::Error::other("the path names no file")))?
        .to_string_lossy()
        .into_owned();
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let mut k = 0u32;
    let (tmp, file) = loop {
        let tmp = dir.join(format!(".{name}.mtlc-tmp-{}-{k}", std::process::id()));
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
        {
            Ok(f) => break (tmp, f),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists && k < 10_000 => k += 1,
            Err(e) => return Err(fail(e)),
        }
    };
    let mut w = io::BufWriter::with_capacity(1 << 16, file);
    let done = write(&mut w)
        .and_then(|()| w.into_inner().map_err(io::IntoInnerError::into_error))
        .and_then(|f| {
            drop(f);
            std::fs::rename(&tmp, path)
        });
    if let Err(e) = done {
        let _ = std::fs::remove_file(&tmp);
        return Err(fail(e));
    }
    Ok(())
}
