//! `mtlc debug parse|ir FILE`: print an intermediate representation. Unstable: the output may
//! change at any time and is meant for developers and snapshots.

use std::io::{self, Write};
use std::path::PathBuf;

use clap::Subcommand;

use super::{Exit, Renderer, Source, failure, front};
use crate::{ir, syntax};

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
}

pub(super) fn run(
    d: &DebugCommand,
    r: &Renderer,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> io::Result<Exit> {
    let (DebugCommand::Parse { file } | DebugCommand::Ir { file }) = d;
    let src = match Source::read(file, r, err)? {
        Ok(s) => s,
        Err(exit) => return Ok(exit),
    };
    let result = match d {
        DebugCommand::Parse { .. } => {
            syntax::parse(&src.text).map(|ast| (format!("{ast:#?}\n"), String::new()))
        }
        DebugCommand::Ir { .. } => front(&src.text).map(|l| {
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
