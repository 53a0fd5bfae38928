//! Integration tests: corpus snapshots per stage, diagnostics of bad inputs, the CLI run
//! in-process, and a no-panic property over random and mutated inputs.

#![allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]

mod cli;
mod corpus;
mod diagnostics;
mod entry_points;
mod generate;
mod limits;
mod monitor;
mod newcomer;
mod no_panic;
mod robust;

use mtlc::cli::{Color, ErrorFormat, Renderer};
use mtlc::diag::Diagnostics;

/// Renders diagnostics as the snapshots show them: graphical, no colour, width 80, no urls.
pub fn render(diags: &Diagnostics, name: &str, src: &str) -> String {
    Renderer::new(ErrorFormat::Human, Color::Never).render(diags, name, src)
}

/// The file name of `path` (snapshots must not depend on where the repository lives).
pub fn file_name(path: &std::path::Path) -> String {
    path.file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// `mtlc args` from the repository root: exit code, then stdout and stderr (for snapshots).
pub fn transcript(args: &[&str]) -> String {
    let (mut out, mut err) = (Vec::new(), Vec::new());
    let code = mtlc::cli::run(
        ["mtlc", "--color", "never"]
            .into_iter()
            .chain(args.iter().copied()),
        &mut out,
        &mut err,
    );
    // Solve times differ from run to run.
    let out: String = String::from_utf8_lossy(&out)
        .lines()
        .map(|l| {
            if l.starts_with("time: ") {
                "time: (elided)\n".to_string()
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    format!(
        "$ mtlc {}\nexit: {}\n--- stdout\n{out}--- stderr\n{}",
        args.join(" "),
        code.code(),
        String::from_utf8_lossy(&err)
    )
}
