//! Peak memory of `mtlc check --trace` against the size of the trace (issue 12, item 13: the
//! target is a peak resident set of at most 4× the CSV's size).
//!
//! Writes a trace of `MEMORY_ROWS` rows (default 10⁷) with the two signals `x`, `y` of
//! `specs/monitor.mtl` (time in steps of its `Ts` = 0.1 s, values from a fixed pseudo-random
//! sequence with three decimals) to `target/bench/trace_memory.csv`, runs the release binary
//! `mtlc check specs/monitor.mtl --trace FILE --format json` as a child process (standard output
//! discarded) and reads the child's peak resident set from `getrusage(RUSAGE_CHILDREN)` after it
//! exits, with its CPU time. Prints one table and writes the numbers to `MEMORY_JSON` (default
//! `target/bench/trace_memory.json`); with `BENCH_DOCS=1` the table goes between the
//! `bench:trace_memory` markers of docs/trace-format.md (`benches/common`). The CSV is removed
//! afterwards unless `MEMORY_KEEP=1`.

mod common;

use std::io::{BufWriter, Write};
use std::path::Path;
use std::process::{Command, Stdio};

use serde_json::{Value, json};

/// The fields of Linux's `struct rusage` up to `ru_maxrss` (x86-64 and aarch64 layout: two
/// `timeval`s of two 64-bit words each, then 14 `long`s).
#[repr(C)]
#[derive(Default)]
struct RUsage {
    utime: [i64; 2],
    stime: [i64; 2],
    longs: [i64; 14],
}

const RUSAGE_CHILDREN: i32 = -1;

#[allow(
    unsafe_code,
    reason = "the declaration of `getrusage`, the one libc call of this bench"
)]
unsafe extern "C" {
    fn getrusage(who: i32, usage: *mut RUsage) -> i32;
}

/// Peak resident set (bytes) and CPU seconds of the largest waited-for child.
#[allow(
    unsafe_code,
    reason = "one libc call: the standard library exposes no child's peak memory"
)]
fn children_usage() -> Option<(u64, f64)> {
    let mut u = RUsage::default();
    // SAFETY: `u` is a valid, writable `struct rusage` prefix of the size the kernel fills
    // (the 14 longs complete the struct).
    let rc = unsafe { getrusage(RUSAGE_CHILDREN, &mut u) };
    if rc != 0 {
        return None;
    }
    let secs = |t: [i64; 2]| t[0] as f64 + t[1] as f64 * 1e-6;
    // ru_maxrss is in KiB on Linux.
    let rss = u64::try_from(u.longs[0]).ok()? * 1024;
    Some((rss, secs(u.utime) + secs(u.stime)))
}

/// Writes `rows` rows of `time,x,y`; returns the file's size in bytes.
fn write_trace(path: &Path, rows: u64) -> Result<u64, String> {
    let file = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut w = BufWriter::with_capacity(1 << 20, file);
    let io = |e: std::io::Error| e.to_string();
    w.write_all(b"time,x,y\n").map_err(io)?;
    let mut state: u64 = 0x2545_f491_4f6c_dd1d;
    let mut next = || {
        // xorshift64: a fixed sequence, so every run reads the same file.
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state % 6000
    };
    for k in 0..rows {
        let (x, y) = (next(), next());
        // x in [-1, 5), y in [-2, 4), three decimals; time k·Ts written exactly.
        writeln!(
            w,
            "{}.{},{:.3},{:.3}",
            k / 10,
            k % 10,
            x as f64 / 1000.0 - 1.0,
            y as f64 / 1000.0 - 2.0
        )
        .map_err(io)?;
    }
    w.flush().map_err(io)?;
    Ok(std::fs::metadata(path).map_err(io)?.len())
}

fn table(run: &Value) -> String {
    let mb = |k: &str| run[k].as_f64().map_or(f64::NAN, |b| b / 1e6);
    format!(
        "Measured {} at commit {} by `cargo bench --bench trace_memory` (load average {}).\n\n\
         | rows | signals | CSV size | peak RSS of `check --trace` | RSS / CSV | target | CPU time |\n\
         |---|---|---|---|---|---|---|\n\
         | {} | 2 | {:.1} MB | {:.1} MB | {:.2}× | ≤ 4× {} | {:.2} s |\n",
        run["date"].as_str().unwrap_or("?"),
        run["commit"].as_str().unwrap_or("?"),
        run["load_average"].as_str().unwrap_or("?"),
        run["rows"],
        mb("csv_bytes"),
        mb("max_rss_bytes"),
        run["ratio"].as_f64().unwrap_or(f64::NAN),
        if run["met"] == true {
            "met"
        } else {
            "**not met**"
        },
        run["cpu_s"].as_f64().unwrap_or(f64::NAN),
    )
}

fn command_text(program: &str, args: &[&str]) -> Option<String> {
    let out = Command::new(program)
        .args(args)
        .current_dir(common::root())
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_owned())
}

fn main() -> Result<(), String> {
    let rows: u64 = std::env::var("MEMORY_ROWS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10_000_000);
    let dir = common::root().join("target/bench");
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    let csv = dir.join("trace_memory.csv");
    let csv_bytes = write_trace(&csv, rows)?;
    let mission = common::root().join("specs/monitor.mtl");
    let status = Command::new(env!("CARGO_BIN_EXE_mtlc"))
        .arg("check")
        .arg(&mission)
        .arg("--trace")
        .arg(&csv)
        .args(["--format", "json"])
        .stdout(Stdio::null())
        .status()
        .map_err(|e| format!("cannot run mtlc: {e}"))?;
    let (rss, cpu) = children_usage().ok_or("getrusage failed")?;
    if std::env::var("MEMORY_KEEP").map_or(true, |v| v != "1") {
        let _ = std::fs::remove_file(&csv);
    }
    let ratio = rss as f64 / csv_bytes as f64;
    let run = json!({
        "bench": "trace_memory",
        "commit": command_text("git", &["rev-parse", "--short", "HEAD"]),
        "date": command_text("date", &["+%F"]),
        "load_average": common::load_average(),
        "rows": rows,
        "signals": 2,
        "csv_bytes": csv_bytes,
        "max_rss_bytes": rss,
        "ratio": ratio,
        "target_ratio": 4.0,
        "met": ratio <= 4.0,
        "cpu_s": cpu,
        "exit": status.code(),
        "command": "mtlc check specs/monitor.mtl --trace target/bench/trace_memory.csv --format json",
    });
    let text = table(&run);
    print!("{text}");
    let out = std::env::var("MEMORY_JSON")
        .map_or_else(|_| dir.join("trace_memory.json"), std::path::PathBuf::from);
    common::write_json(&out, &run)?;
    println!("wrote {}", out.display());
    common::publish("trace_memory", &["docs/trace-format.md"], &text, &out)
}
