//! `mtlc monitor FILE [--spec NAME]`: online monitoring of a trace streamed on standard input.
//!
//! Consumes: a mission file and CSV rows on standard input (header first, see
//! `docs/trace-format.md`). Produces: on standard output a CSV `index,time,<spec>…` with one row
//! per index, written as soon as every spec's verdict at that index is decided
//! ([`crate::semantics::monitor`]); on standard error a summary line per spec.

use std::io::{self, Write};
use std::path::PathBuf;

use clap::Args;

use super::{Exit, Renderer, Source, failure, front, select_spec};
use crate::diag::Diagnostics;
use crate::{analysis, semantics};

/// Arguments of `mtlc monitor`.
#[derive(Debug, Args)]
pub struct MonitorArgs {
    /// The mission file.
    pub file: PathBuf,
    /// Monitor only this spec (default: every spec, one verdict column each).
    #[arg(long)]
    pub spec: Option<String>,
}

pub(super) fn run(
    a: &MonitorArgs,
    input: impl io::Read,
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
        Err(d) => {
            err.write_all(r.render(&d, &src.name, &src.text).as_bytes())?;
            return Ok(failure(&d));
        }
    };
    err.write_all(r.render(&lowered.warnings, &src.name, &src.text).as_bytes())?;
    let mut mission = lowered.mission;
    if let Some(name) = &a.spec {
        if let Err(d) = select_spec(&mut mission, name) {
            err.write_all(r.render(&d, &src.name, &src.text).as_bytes())?;
            return Ok(Exit::Usage);
        }
    }
    let analysed = match analysis::analyse(mission) {
        Ok(x) => x,
        Err(d) => {
            err.write_all(r.render(&d, &src.name, &src.text).as_bytes())?;
            return Ok(failure(&d));
        }
    };
    let m = &analysed.mission;
    let specs: Vec<&crate::ir::Spec> = m.specs.iter().collect();
    match semantics::monitor_csv(input, m, &specs, out)? {
        Ok(summary) => {
            out.flush()?;
            for (spec, (s, u, v)) in specs.iter().zip(&summary.counts) {
                writeln!(
                    err,
                    "spec `{}`: {s} satisfied, {v} violated, {u} undetermined",
                    spec.name.value
                )?;
            }
            writeln!(
                err,
                "{} samples; {} indices decided online; at most {} samples held",
                summary.samples, summary.decided_online, summary.peak_retained
            )?;
            Ok(Exit::Valid)
        }
        Err(located) => {
            out.flush()?;
            let d = Diagnostics::from(located.diagnostic);
            let (name, text) = match located.line.as_deref() {
                Some((no, text)) => (format!("<stdin> line {no}"), text.as_str()),
                None => ("<stdin>".to_string(), ""),
            };
            err.write_all(r.render(&d, &name, text).as_bytes())?;
            Ok(failure(&d))
        }
    }
}
