//! The `mtlc` command line (see [`mtlc::cli`]).

use std::process::ExitCode;

fn main() -> ExitCode {
    let mut err = std::io::stderr().lock();
    let code = mtlc::cli::guarded(
        || {
            mtlc::cli::run(
                std::env::args_os(),
                &mut std::io::stdout().lock(),
                &mut std::io::stderr(),
            )
        },
        &mut err,
    );
    ExitCode::from(code.code())
}
