//! The `mtlc` command line: argument parsing, the front-end pipeline and diagnostic rendering.
//!
//! Consumes: command-line arguments and the files they name. Produces: text on the given output
//! and error streams and an [`Exit`] status. [`run`] is the whole program, so tests run it
//! in-process; `main.rs` only forwards the process arguments and streams.

mod check;
mod debug;
mod emit;
mod interrupt;
mod monitor;
mod progress;
pub mod render;
mod seeds;
mod summarize;
mod synth;

use std::ffi::OsString;
use std::io::Write;
use std::path::Path;

use clap::{Parser, Subcommand, ValueEnum};

use crate::diag::{Diagnostics, codes};
use crate::{ir, lower, syntax};

pub use render::Renderer;

/// The process exit status of `mtlc`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Exit {
    /// 0: the input is valid.
    Valid,
    /// 1: the input is invalid (a syntax, name, shape or analysis error).
    Invalid,
    /// 2: the command line is wrong or a file cannot be read.
    Usage,
    /// 3: an internal error (a bug in mtlc).
    Internal,
    /// 4: no plan satisfies the spec (the model is infeasible).
    Infeasible,
    /// 5: the solver stopped without a plan (limits, numerical trouble).
    SolverFailure,
    /// 6: the closed loop ran to its end, but its spec is violated on the realised trajectory
    /// or every solve failed (possible with `--on-failure keep`).
    Unmet,
    /// 130: the closed loop was interrupted (SIGINT, SIGTERM); its results so far were written.
    Interrupted,
    /// 141 (128 + SIGPIPE, what a shell reports for a tool the signal ended): the reader of
    /// standard output went away (`mtlc check F | head -c1`); mtlc stops quietly.
    BrokenPipe,
}

impl Exit {
    /// The numeric exit code.
    pub fn code(self) -> u8 {
        match self {
            Exit::Valid => 0,
            Exit::Invalid => 1,
            Exit::Usage => 2,
            Exit::Internal => 3,
            Exit::Infeasible => 4,
            Exit::SolverFailure => 5,
            Exit::Unmet => 6,
            Exit::Interrupted => 130,
            Exit::BrokenPipe => 141,
        }
    }
}

/// How diagnostics are rendered.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ErrorFormat {
    /// Graphical, with the source excerpt underlined.
    Human,
    /// Plain narrated text (screen readers, logs).
    Plain,
    /// One JSON object per diagnostic, one per line.
    Json,
}

/// When to use colour in human-readable diagnostics.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Color {
    /// Colour when standard error is a terminal and `NO_COLOR` is unset.
    Auto,
    /// Always colour.
    Always,
    /// Never colour.
    Never,
}

/// Compiler and checker for MTL relay–explorer missions.
#[derive(Debug, Parser)]
#[command(
    name = "mtlc",
    version,
    about,
    after_help = "Exit codes: 0 valid, 1 invalid input, 2 usage error, 3 internal error, \
                  4 infeasible (no plan), 5 solver failure, 6 closed loop finished with its spec \
                  violated or every solve failed, 130 interrupted."
)]
pub struct Cli {
    /// How diagnostics are rendered.
    #[arg(
        long,
        global = true,
        value_enum,
        env = "MTLC_ERROR_FORMAT",
        default_value = "human",
        help_heading = "Global options"
    )]
    pub error_format: ErrorFormat,
    /// When to colour diagnostics.
    #[arg(
        long,
        global = true,
        value_enum,
        default_value = "auto",
        help_heading = "Global options"
    )]
    pub color: Color,
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Parse, lower and analyse a mission and print the report.
    Check(check::CheckArgs),
    /// Print intermediate representations (unstable: the output may change at any time).
    #[command(subcommand)]
    Debug(debug::DebugCommand),
    /// Write the mixed-integer model of a spec (text, LP, MPS or JSON).
    Emit(emit::EmitArgs),
    /// Plan the relay open loop, or run the closed loop with `--simulate`.
    Synth(synth::SynthArgs),
    /// One table of closed-loop runs from their `--out` folders.
    Summarize(summarize::SummarizeArgs),
    /// Monitor a trace streamed on standard input (CSV), writing each index's verdicts once decided.
    Monitor(monitor::MonitorArgs),
}

/// Runs `mtlc` with `args` (including the program name), writing to `out` and `err`.
pub fn run<I, T>(args: I, out: &mut dyn Write, err: &mut dyn Write) -> Exit
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let args: Vec<OsString> = args.into_iter().map(Into::into).collect();
    let command = command_line(&args);
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            let text = e.render().to_string();
            return if e.use_stderr() {
                let _ = write!(err, "{text}");
                Exit::Usage
            } else {
                let _ = write!(out, "{text}");
                Exit::Valid
            };
        }
    };
    let renderer = Renderer::new(cli.error_format, cli.color);
    let result = match &cli.command {
        Command::Check(a) => check::run(a, &renderer, out, err),
        Command::Debug(d) => debug::run(d, &renderer, out, err),
        Command::Emit(a) => emit::run(a, &renderer, out, err),
        Command::Synth(a) => synth::run(a, &command, &renderer, out, err),
        Command::Summarize(a) => summarize::run(a, &renderer, out, err),
        Command::Monitor(a) => monitor::run(a, std::io::stdin().lock(), &renderer, out, err),
    }
    .and_then(|exit| out.flush().map(|()| exit));
    match result {
        Ok(exit) => exit,
        // The reader of standard output has gone (`| head`): stop quietly, as Unix tools do.
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Exit::BrokenPipe,
        Err(e) => {
            // Standard output (or error) is closed or its disk is full: say so where we still
            // can, and exit as for any file that cannot be written.
            let _ = writeln!(err, "error: cannot write the output: {e}");
            let _ = err.flush();
            Exit::Usage
        }
    }
}

/// The model `mtlc emit ARGS` writes, for benchmarks and tests that must solve exactly that
/// model (it is what `mtlc synth` solves at the same step): `args` are those after `emit`, e.g.
/// `["specs/paper.mtl", "--spec", "s1_phi1", "-N", "20"]` (`--format` is ignored). A usage
/// error or a failing stage is rendered on `err` as plain text, as `mtlc` would, and its exit
/// status returned.
pub fn emitted_model<I, T>(
    args: I,
    err: &mut dyn Write,
) -> Result<crate::milp::encode::Encoded, Exit>
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let argv = ["mtlc", "emit"]
        .into_iter()
        .map(OsString::from)
        .chain(args.into_iter().map(Into::into));
    let cli = match Cli::try_parse_from(argv) {
        Ok(c) => c,
        Err(e) => {
            let _ = write!(err, "{}", e.render());
            return Err(Exit::Usage);
        }
    };
    let Command::Emit(a) = &cli.command else {
        return Err(Exit::Usage);
    };
    let renderer = Renderer::new(ErrorFormat::Plain, Color::Never);
    match emit::model(a, &renderer, err) {
        Ok(m) => m.map(|(enc, _)| enc),
        Err(_) => Err(Exit::Usage),
    }
}

/// Runs `body` (the whole of `mtlc`) so that a panic — a bug in mtlc — becomes a short report on
/// `err` and exit status 3, as `docs/cli.md` promises, instead of Rust's default message and
/// status 101. The panic message is kept from the default hook on this thread for the
/// duration (other threads keep the previous hook); the report names the panic's message and
/// place, and asks for the input that caused it.
pub fn guarded(body: impl FnOnce() -> Exit, err: &mut dyn Write) -> Exit {
    use std::sync::{Arc, Mutex};
    let caught = Arc::new(Mutex::new(None::<String>));
    let record = Arc::clone(&caught);
    let previous: Arc<dyn Fn(&std::panic::PanicHookInfo<'_>) + Send + Sync> =
        Arc::from(std::panic::take_hook());
    let others = Arc::clone(&previous);
    let me = std::thread::current().id();
    std::panic::set_hook(Box::new(move |info| {
        if std::thread::current().id() != me {
            return others(info);
        }
        let what = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| (*s).to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".to_string());
        let place = info
            .location()
            .map_or_else(String::new, |l| format!(" at {}:{}", l.file(), l.line()));
        if let Ok(mut c) = record.lock() {
            *c = Some(format!("{what}{place}"));
        }
    }));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(body));
    std::panic::set_hook(Box::new(move |info| previous(info)));
    match result {
        Ok(exit) => exit,
        Err(_) => {
            let what = caught
                .lock()
                .ok()
                .and_then(|mut c| c.take())
                .unwrap_or_else(|| "unknown panic".to_string());
            let _ = writeln!(
                err,
                "error[{}]: internal error (a bug in mtlc): {}\n  = help: please report it with the command line and the input files that caused it",
                codes::E0000_BUG.as_str(),
                render::sanitize(&what),
            );
            let _ = err.flush();
            Exit::Internal
        }
    }
}

/// The command line as a shell would take it back: the program's file name, then every
/// argument, single-quoted when it holds anything but `A-Za-z0-9_-./:=,+@`.
fn command_line(args: &[OsString]) -> String {
    let mut words = Vec::with_capacity(args.len());
    for (k, a) in args.iter().enumerate() {
        let a = a.to_string_lossy();
        let a = if k == 0 {
            Path::new(a.as_ref())
                .file_name()
                .map_or_else(|| a.to_string(), |f| f.to_string_lossy().into_owned())
        } else {
            a.into_owned()
        };
        let plain = !a.is_empty()
            && a.chars()
                .all(|c| c.is_ascii_alphanumeric() || "_-./:=,+@".contains(c));
        words.push(if plain {
            a
        } else {
            format!("'{}'", a.replace('\'', "'\\''"))
        });
    }
    words.join(" ")
}

/// A mission file read from disk.
pub struct Source {
    /// The name shown in diagnostics (the path as given).
    pub name: String,
    /// The text.
    pub text: String,
}

impl Source {
    /// Reads `path` (`-`: standard input, shown as `<stdin>`); on failure writes a message to
    /// `err` and returns the exit status (usage error if the file cannot be read, invalid input
    /// if it is not UTF-8 text). A UTF-8 byte-order mark at the start becomes three spaces, so
    /// the text parses and every span still points at the same bytes.
    fn read(
        path: &Path,
        r: &Renderer,
        err: &mut dyn Write,
    ) -> std::io::Result<Result<Source, Exit>> {
        let stdin = path.as_os_str() == "-";
        let name = if stdin {
            "<stdin>".to_string()
        } else {
            path.display().to_string()
        };
        let read = if stdin {
            let mut b = Vec::new();
            std::io::Read::read_to_end(&mut std::io::stdin().lock(), &mut b).map(|_| b)
        } else {
            std::fs::read(path)
        };
        let bytes = match read.map(|mut b| {
            if b.starts_with(&[0xef, 0xbb, 0xbf]) {
                b[..3].fill(b' ');
            }
            b
        }) {
            Ok(b) => b,
            Err(e) => {
                writeln!(err, "error: cannot read `{name}`: {e}")?;
                return Ok(Err(Exit::Usage));
            }
        };
        match String::from_utf8(bytes) {
            Ok(text) => Ok(Ok(Source { name, text })),
            Err(e) => {
                let at = e.utf8_error().valid_up_to();
                let text = String::from_utf8_lossy(e.as_bytes()).into_owned();
                let d = crate::diag::Diagnostic::error(
                    codes::E0109_NOT_UTF8,
                    format!("`{name}` is not UTF-8 text"),
                )
                .with_label(
                    crate::diag::Span::new(at, at + char::REPLACEMENT_CHARACTER.len_utf8()),
                    "invalid byte",
                )
                .with_help("save the mission file as UTF-8");
                err.write_all(r.render(&d.into(), &name, &text).as_bytes())?;
                Ok(Err(Exit::Invalid))
            }
        }
    }
}

/// A trace CSV named on the command line, read as a stream (its text is loaded again only to
/// render a diagnostic that points into it).
pub(crate) struct TraceFile {
    name: String,
    path: std::path::PathBuf,
}

impl TraceFile {
    /// Streams `path` as the trace of `mission` ([`crate::semantics::Trace::for_mission`]); on
    /// failure writes the message and returns the exit status (usage error if the file cannot
    /// be opened, else the diagnostic's).
    fn read(
        path: &Path,
        mission: &ir::Mission,
        r: &Renderer,
        err: &mut dyn Write,
    ) -> std::io::Result<Result<(TraceFile, crate::semantics::Trace), Exit>> {
        let file = TraceFile {
            name: path.display().to_string(),
            path: path.to_path_buf(),
        };
        let f = match std::fs::File::open(path) {
            Ok(f) => f,
            Err(e) => {
                writeln!(err, "error: cannot read `{}`: {e}", file.name)?;
                return Ok(Err(Exit::Usage));
            }
        };
        match crate::semantics::Trace::for_mission(std::io::BufReader::new(f), mission) {
            Ok(t) => Ok(Ok((file, t))),
            Err(d) => Ok(Err(file.report(&d.into(), r, err)?)),
        }
    }

    /// Writes `d` with the trace's text as source; the exit status for it.
    fn report(&self, d: &Diagnostics, r: &Renderer, err: &mut dyn Write) -> std::io::Result<Exit> {
        let text = std::fs::read(&self.path)
            .map(|b| String::from_utf8_lossy(&b).into_owned())
            .unwrap_or_default();
        err.write_all(r.render(d, &self.name, &text).as_bytes())?;
        Ok(failure(d))
    }
}

/// Parses and lowers `src`: the mission and its warnings, or every diagnostic found.
pub fn front(src: &str) -> Result<lower::Lowered, Diagnostics> {
    let ast = syntax::parse(src)?;
    lower::lower(&ast)
}

/// The exit status for a failed stage: internal if any diagnostic is a bug, invalid otherwise.
fn failure(diags: &Diagnostics) -> Exit {
    if diags.iter().any(|d| d.code == codes::E0000_BUG) {
        Exit::Internal
    } else {
        Exit::Invalid
    }
}

/// Keeps only the spec called `name`, or returns the E0222 diagnostic.
fn select_spec(mission: &mut ir::Mission, name: &str) -> Result<(), Diagnostics> {
    if mission.spec(name).is_some() {
        mission.specs.retain(|s| s.name.value == name);
        return Ok(());
    }
    let names: Vec<&str> = mission
        .specs
        .iter()
        .map(|s| s.name.value.as_str())
        .collect();
    let help = match lower::did_you_mean(name, names.iter().copied()) {
        Some(s) => format!("did you mean `{s}`?"),
        None if names.is_empty() => "the mission declares no spec".to_string(),
        None => format!(
            "the specs are {}",
            names
                .iter()
                .map(|n| format!("`{n}`"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    Err(crate::diag::Diagnostic::error(
        codes::E0222_UNKNOWN_SPEC,
        format!("the mission has no spec `{name}`"),
    )
    .with_help(help)
    .into())
}
