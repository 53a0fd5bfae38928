//! `mtlc debug parse|ir FILE` and `mtlc debug progress FILE --trace CSV --at L`: print an
//! intermediate representation or the progressed spec [φ]^ℓ₀. Unstable: the output may
//! change at any time and is meant for developers and snapshots.

use std::io::{self, Write};
use std::path::{Path, PathBuf};

use clap::Subcommand;

use super::{Exit, Renderer, Source, TraceFile, failure, front};
use crate::{analysis, ir, semantics, syntax};

/// The `debug` subcommands.
#[derive(Debug, Subcommand)]
pub enum DebugCommand {
    /// Print the syntax tree (unstable).
    Parse {
        /// The mission file.
        file: PathBuf,
    },
    /// Print the lowered IR (unstable).
    Ir {
        /// The mission file.
        file: PathBuf,
    },
    /// Print each spec progressed over the first L + 1 samples of a trace (unstable).
    Progress {
        /// The mission file.
        file: PathBuf,
        /// The recorded trace (CSV).
        #[arg(long)]
        trace: PathBuf,
        /// The step ℓ.
        #[arg(long)]
        at: usize,
        /// Only this spec.
        #[arg(long)]
        spec: Option<String>,
    },
}

pub(super) fn run(
    d: &DebugCommand,
    r: &Renderer,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> io::Result<Exit> {
    let file = match d {
        DebugCommand::Parse { file } | DebugCommand::Ir { file } => file,
        DebugCommand::Progress {
            file,
            trace,
            at,
            spec,
        } => return progress(file, trace, *at, spec.as_deref(), r, out, err),
    };
    let src = match Source::read(file, r, err)? {
        Ok(s) => s,
        Err(exit) => return Ok(exit),
    };
    let result = match d {
        DebugCommand::Parse { .. } => {
            syntax::parse(&src.text).map(|ast| (format!("{ast:#?}\n"), String::new()))
        }
        DebugCommand::Ir { .. } | DebugCommand::Progress { .. } => front(&src.text).map(|l| {
            let warnings = r.render(&l.warnings, &src.name, &src.text);
            (ir::print::mission(&l.mission), warnings)
        }),
    };
    match result {
        Ok((text, warnings)) => {
            err.write_all(warnings.as_bytes())?;
            out.write_all(text.as_bytes())?;
            Ok(Exit::Valid)
        }
        Err(diags) => {
            err.write_all(r.render(&diags, &src.name, &src.text).as_bytes())?;
            Ok(failure(&diags))
        }
    }
}

fn progress(
    file: &Path,
    trace: &Path,
    at: usize,
    spec: Option<&str>,
    r: &Renderer,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> io::Result<Exit> {
    let src = match Source::read(file, r, err)? {
        Ok(s) => s,
        Err(exit) => return Ok(exit),
    };
    let analysed = match front(&src.text).and_then(|l| analysis::analyse(l.mission)) {
        Ok(a) => a,
        Err(d) => {
            err.write_all(r.render(&d, &src.name, &src.text).as_bytes())?;
            return Ok(failure(&d));
        }
    };
    let (file, t) = match TraceFile::read(trace, &analysed.mission, r, err)? {
        Ok(t) => t,
        Err(exit) => return Ok(exit),
    };
    match semantics::debug_progress(&analysed.mission, &t, spec, at) {
        Ok(t) => {
            out.write_all(t.as_bytes())?;
            Ok(Exit::Valid)
        }
        Err(d) => file.report(&d, r, err),
    }
}
