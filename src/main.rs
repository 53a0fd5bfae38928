//! The `mtlc` command line (see [`mtlc::cli`]).

use std::process::ExitCode;

fn main() -> ExitCode {
    let code = mtlc::cli::run(
        std::env::args_os(),
        &mut std::io::stdout().lock(),
        &mut std::io::stderr().lock(),
    );
    ExitCode::from(code.code())
}
