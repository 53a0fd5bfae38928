//! The contract every entry point keeps on any input, as one function per entry point over raw
//! bytes: the fuzz targets of `fuzz/` call these, and the generator test below (and
//! `no_panic.rs`) calls them with structured inputs in the normal test suite.
//!
//! Each function writes its input into temporary files, runs the subcommand through
//! [`mtlc::cli::run`] (what the binary runs) with `--error-format json`, and asserts: no panic
//! (a panic fails the caller), no internal error (exit 3), and an invalid input (exit 1) is
//! explained by at least one coded error diagnostic (`mtlc::E…`) on standard error. Inputs are
//! split at the first NUL byte: the mission before it, a trace CSV after it.

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};

/// The mission used when the input brings none (its signals `x`, `y` suit a fuzzed trace).
const MONITOR: &str = include_str!("../../specs/monitor.mtl");

/// Node limit of the fuzzed `synth` (a small work limit, so a case never runs long).
pub const SYNTH_NODES: &str = "20";

/// Horizon of the fuzzed `synth` and `emit` (keeps the encoded model small).
pub const HORIZON: &str = "3";

/// A temporary file removed on drop.
struct Temp(PathBuf);

impl Temp {
    fn new(ext: &str, bytes: &[u8]) -> Temp {
        static NEXT: AtomicU64 = AtomicU64::new(0);
        let k = NEXT.fetch_add(1, Ordering::Relaxed);
        let path =
            std::env::temp_dir().join(format!("mtlc-entry-{}-{k}.{ext}", std::process::id()));
        std::fs::write(&path, bytes).expect("the temporary directory is writable");
        Temp(path)
    }

    fn arg(&self) -> String {
        self.0.display().to_string()
    }
}

impl Drop for Temp {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// The mission and trace parts of `data` (an empty mission part is [`MONITOR`]).
fn split(data: &[u8]) -> (Vec<u8>, Vec<u8>) {
    match data.iter().position(|&b| b == 0) {
        Some(0) => (MONITOR.as_bytes().to_vec(), data[1..].to_vec()),
        Some(i) => (data[..i].to_vec(), data[i + 1..].to_vec()),
        None => (data.to_vec(), Vec::new()),
    }
}

/// Runs `mtlc --error-format json ARGS` and checks the contract; returns the exit code.
fn run(args: &[String]) -> u8 {
    let (mut out, mut err) = (Vec::new(), Vec::new());
    let exit = mtlc::cli::run(
        ["mtlc", "--error-format", "json", "--color", "never"]
            .into_iter()
            .map(String::from)
            .chain(args.iter().cloned()),
        &mut out,
        &mut err,
    );
    let err = String::from_utf8_lossy(&err);
    let code = exit.code();
    assert_ne!(code, 3, "internal error: mtlc {}\n{err}", args.join(" "));
    if code == 1 {
        let coded = err.lines().any(|l| {
            serde_json::from_str::<serde_json::Value>(l).is_ok_and(|d| {
                d["severity"] == "error"
                    && d["code"].as_str().is_some_and(|c| c.starts_with("mtlc::E"))
            })
        });
        assert!(
            coded,
            "exit 1 without a coded error: mtlc {}\n{err}",
            args.join(" ")
        );
    }
    code
}

/// `mtlc check FILE`.
pub fn check(data: &[u8]) -> u8 {
    let (mission, _) = split(data);
    let m = Temp::new("mtl", &mission);
    run(&["check".into(), m.arg()])
}

/// `mtlc check FILE --trace CSV`.
pub fn check_trace(data: &[u8]) -> u8 {
    let (mission, trace) = split(data);
    let (m, t) = (Temp::new("mtl", &mission), Temp::new("csv", &trace));
    run(&["check".into(), m.arg(), "--trace".into(), t.arg()])
}

/// `mtlc emit FILE -N 3 --format lp` (and JSON when the input's length is odd, MPS when it is
/// a multiple of 3).
pub fn emit(data: &[u8]) -> u8 {
    let (mission, _) = split(data);
    let format = match data.len() % 6 {
        1 | 5 => "json",
        0 | 3 => "mps",
        _ => "lp",
    };
    let m = Temp::new("mtl", &mission);
    run(&[
        "emit".into(),
        m.arg(),
        "-N".into(),
        HORIZON.into(),
        "--format".into(),
        format.into(),
    ])
}

/// `mtlc synth FILE -N 3 --node-limit 20`.
pub fn synth(data: &[u8]) -> u8 {
    let (mission, _) = split(data);
    let m = Temp::new("mtl", &mission);
    run(&[
        "synth".into(),
        m.arg(),
        "-N".into(),
        HORIZON.into(),
        "--node-limit".into(),
        SYNTH_NODES.into(),
        "-q".into(),
    ])
}

/// `mtlc debug progress FILE --trace CSV --at L`, L the input's length modulo 8.
pub fn progress(data: &[u8]) -> u8 {
    let (mission, trace) = split(data);
    let (m, t) = (Temp::new("mtl", &mission), Temp::new("csv", &trace));
    run(&[
        "debug".into(),
        "progress".into(),
        m.arg(),
        "--trace".into(),
        t.arg(),
        "--at".into(),
        (data.len() % 8).to_string(),
    ])
}
