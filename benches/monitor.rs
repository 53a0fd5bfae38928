//! Online monitoring against the offline CSV path (`cargo bench --bench monitor`).
//!
//! The four formulas of `benches/semantics.rs` (`G[0,10](x>0)`, `F[0,100](x>0.5)`,
//! `G(F[0,20](x>0) & F[0,6](y<0))`, `(x>0) U[0,50] (y>0)`) over its noisy sine trace (repeated
//! every 2¹⁶ samples), generated as CSV text on the fly (`time,x,y`, four decimals) so that no
//! input is held in memory: for each formula and trace length, the offline path (`mtlc check
//! --trace`: [`Trace::for_mission`] then [`semantics::check_trace`]) and the online monitor
//! ([`semantics::monitor_csv`], every index's verdict written to a sink) read the same stream.
//! First, one long stream of a bounded formula through the monitor, with the process's peak
//! resident memory recorded after 10⁶, 10⁷, … samples: it stays flat.
//!
//! Times are on-CPU seconds of this thread (Linux `schedstat`; wall time elsewhere) and include
//! generating the CSV text, whose cost alone is a row of its own. Peak memory is `VmHWM`, reset
//! to the resident size before every run (`/proc/self/clear_refs`), so a row's peak is its own
//! plus whatever the allocator kept from the rows before it.
//!
//! Environment: `MONITOR_SHORT` trace lengths of the side-by-side rows, comma-separated (default
//! `1000000,10000000`); `MONITOR_LONG` length of the long stream (default 10⁸, 0 skips it).
//! Beside those two, the per-sample signal of `mtlc check --trace --signal` on the same stream:
//! [`Trace::for_mission`], then [`semantics::signal::signals`] (the verdicts and the robustness
//! pair of the spec at every index), once alone (path `signal (table only, no CSV)`, the same
//! work as the offline path's but for every index instead of the fixing index and witness) and
//! once with [`SignalTable::write_csv`] into a sink (path `signal (--signal: table + CSV)`). The
//! CLI also runs the checker for its report, so `check --trace --signal` costs about the offline
//! row plus the difference between the two signal rows.
//!
//! Rows are written as JSON to `MONITOR_JSON` (default `target/monitor.json`) and the table
//! printed is rendered from that JSON; `MONITOR_TABLE=file.json cargo bench --bench monitor`
//! re-renders it without running anything. With `BENCH_DOCS=1` the table replaces the one
//! between the `bench:monitor` markers of docs/semantics.md and the JSON is copied to
//! `docs/bench/monitor.json` (`benches/common`).

use std::io::{self, Read};
use std::time::Instant;

use mtlc::semantics::{self, SignalTable, Trace};
use serde_json::{Value, json};

mod common;

/// The documents that show the table.
const DOCS: [&str; 1] = ["docs/semantics.md"];

const MISSION: &str = "signal x, y;
spec g10 = G[0, 10] (x > 0);
spec f100 = F[0, 100] (x > 0.5);
spec gf = G (F[0, 20] (x > 0) & F[0, 6] (y < 0));
spec until = (x > 0) U[0, 50] (y > 0);
";

/// The spec name and its formula as `benches/semantics.rs` prints it.
const SPECS: [(&str, &str); 4] = [
    ("g10", "G[0,10](x>0)"),
    ("f100", "F[0,100](x>0.5)"),
    ("gf", "G(F[0,20](x>0) & F[0,6](y<0))"),
    ("until", "(x>0) U[0,50] (y>0)"),
];

/// The bounded formula of the long stream.
const LONG_SPEC: &str = "f100";

/// Rows of the trace's `x,y` cells generated once; row k of a stream uses row k mod `CYCLE`
/// (the windows are far shorter), so producing the text costs little next to reading it.
const CYCLE: usize = 1 << 16;

/// The `x,y` cells of one cycle: x, y = sinusoids + LCG noise, as in `benches/semantics.rs`.
fn cycle() -> Vec<String> {
    let mut state: u64 = 0x2545_F491_4F6C_DD1D;
    let mut noise = move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    (0..CYCLE)
        .map(|k| {
            let t = k as f64 * 0.01;
            let x = (0.7 * t).sin() + 0.3 * noise();
            let y = (0.23 * t).cos() + 0.3 * noise();
            format!("{x:.4},{y:.4}\n")
        })
        .collect()
}

/// The CSV text of the benchmark trace, produced on demand: `time,x,y` then `len` rows with
/// `time` = k. It records the peak resident memory each time the rows produced reach a
/// checkpoint.
struct Csv<'c> {
    cells: &'c [String],
    len: usize,
    next: usize,
    buf: Vec<u8>,
    at: usize,
    checkpoints: Vec<usize>,
    peaks: Vec<(usize, f64)>,
}

impl<'c> Csv<'c> {
    fn new(cells: &'c [String], len: usize, checkpoints: Vec<usize>) -> Self {
        Csv {
            cells,
            len,
            next: 0,
            buf: b"time,x,y\n".to_vec(),
            at: 0,
            checkpoints,
            peaks: Vec::new(),
        }
    }

    /// Replaces the buffer with the next rows, about 64 KiB of text.
    fn refill(&mut self) {
        use std::io::Write as _;
        self.buf.clear();
        self.at = 0;
        while self.next < self.len && self.buf.len() < 64 * 1024 {
            if self.checkpoints.first() == Some(&self.next) {
                self.checkpoints.remove(0);
                self.peaks.push((self.next, peak_mib()));
            }
            let _ = write!(self.buf, "{},", self.next);
            self.buf
                .extend_from_slice(self.cells[self.next % CYCLE].as_bytes());
            self.next += 1;
        }
    }
}

impl Read for Csv<'_> {
    fn read(&mut self, out: &mut [u8]) -> io::Result<usize> {
        if self.at == self.buf.len() {
            self.refill();
        }
        let n = out.len().min(self.buf.len() - self.at);
        out[..n].copy_from_slice(&self.buf[self.at..self.at + n]);
        self.at += n;
        Ok(n)
    }
}

/// On-CPU time of this thread in seconds; wall time where unavailable.
fn cpu_s(start: Instant) -> impl Fn() -> f64 {
    let read = || -> Option<f64> {
        let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
        Some(text.split_whitespace().next()?.parse::<f64>().ok()? / 1e9)
    };
    let c0 = read();
    move || match (c0, read()) {
        (Some(a), Some(b)) => b - a,
        _ => start.elapsed().as_secs_f64(),
    }
}

/// `VmHWM` in MiB (0 where unavailable).
fn peak_mib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
            line.split_whitespace().nth(1)?.parse::<f64>().ok()
        })
        .map_or(0.0, |kib| kib / 1024.0)
}

/// Resets `VmHWM` to the current resident size.
fn reset_peak() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

fn env_list(key: &str, default: &str) -> Vec<usize> {
    std::env::var(key)
        .unwrap_or_else(|_| default.to_owned())
        .split(',')
        .filter_map(|v| v.trim().parse().ok())
        .collect()
}

fn table(rows: &[Value]) -> String {
    let mut s = String::from(
        "| formula | samples | path | CPU s | M samples/s | peak memory (MiB) |\n|---|---:|---|---:|---:|---:|\n",
    );
    for r in rows {
        let f = |k: &str| r[k].as_f64().unwrap_or(f64::NAN);
        let cpu = r["cpu_s"]
            .as_f64()
            .map_or_else(|| "—".to_owned(), |c| format!("{c:.2}"));
        let rate = r["msamples_per_s"]
            .as_f64()
            .map_or_else(|| "—".to_owned(), |c| format!("{c:.2}"));
        s.push_str(&format!(
            "| `{}` | {} | {} | {cpu} | {rate} | {:.0} |\n",
            r["formula"].as_str().unwrap_or("?"),
            r["samples"],
            r["path"].as_str().unwrap_or("?"),
            f("peak_mib"),
        ));
    }
    s
}

fn main() -> Result<(), String> {
    if let Ok(path) = std::env::var("MONITOR_TABLE") {
        let path = std::path::PathBuf::from(path);
        let rows = common::read_json(&path)?;
        let t = table(rows.as_array().ok_or("the JSON is not a list of rows")?);
        print!("{t}");
        return common::publish("monitor", &DOCS, &t, &path);
    }
    let analysed = mtlc::compile(MISSION).map_err(|d| format!("{d:?}"))?;
    let m = &analysed.mission;
    let cells = cycle();
    let short = env_list("MONITOR_SHORT", "1000000,10000000");
    let long = env_list("MONITOR_LONG", "100000000")
        .first()
        .copied()
        .unwrap_or(0);
    let mut rows = Vec::new();
    let mut record = |row: Value| {
        eprintln!("{row}");
        rows.push(row);
    };
    let rate = |n: usize, s: f64| n as f64 / s / 1e6;
    for &n in &short {
        reset_peak();
        let clock = cpu_s(Instant::now());
        let copied = io::copy(&mut Csv::new(&cells, n, Vec::new()), &mut io::sink())
            .map_err(|e| e.to_string())?;
        let c = clock();
        record(
            json!({"formula": "(CSV text only)", "samples": n, "path": "generate", "cpu_s": c, "msamples_per_s": rate(n, c), "peak_mib": peak_mib(), "bytes": copied}),
        );
    }
    if long > 0 {
        let (spec, formula) = SPECS
            .iter()
            .find(|(s, _)| *s == LONG_SPEC)
            .copied()
            .ok_or("no long spec")?;
        let s = m.spec(spec).ok_or(format!("no spec {spec}"))?;
        let checkpoints: Vec<usize> =
            std::iter::successors(Some(1_000_000usize), |k| k.checked_mul(10))
                .take_while(|k| *k < long)
                .collect();
        reset_peak();
        let clock = cpu_s(Instant::now());
        let mut csv = Csv::new(&cells, long, checkpoints);
        let summary = semantics::monitor_csv(&mut csv, m, &[s], &mut io::sink())
            .map_err(|e| e.to_string())?
            .map_err(|d| format!("{:?}", d.diagnostic))?;
        let c = clock();
        for (k, peak) in &csv.peaks {
            record(
                json!({"formula": formula, "samples": k, "path": "online, long stream (peak so far)", "cpu_s": null, "msamples_per_s": null, "peak_mib": peak}),
            );
        }
        record(
            json!({"formula": formula, "samples": long, "path": "online, long stream (whole)", "cpu_s": c, "msamples_per_s": rate(long, c), "peak_mib": peak_mib(), "held": summary.peak_retained}),
        );
    }
    for (spec, formula) in SPECS {
        let s = m.spec(spec).ok_or(format!("no spec {spec}"))?;
        for &n in &short {
            reset_peak();
            let clock = cpu_s(Instant::now());
            let trace = Trace::for_mission(io::BufReader::new(Csv::new(&cells, n, Vec::new())), m)
                .map_err(|d| format!("{d:?}"))?;
            let report =
                semantics::check_trace(m, &trace, Some(spec)).map_err(|d| format!("{d:?}"))?;
            let c = clock();
            drop(trace);
            let verdict = report.specs[0].verdict.as_str();
            record(
                json!({"formula": formula, "samples": n, "path": "offline (check --trace)", "cpu_s": c, "msamples_per_s": rate(n, c), "peak_mib": peak_mib(), "verdict": verdict}),
            );
            reset_peak();
            let clock = cpu_s(Instant::now());
            let summary =
                semantics::monitor_csv(Csv::new(&cells, n, Vec::new()), m, &[s], &mut io::sink())
                    .map_err(|e| e.to_string())?
                    .map_err(|d| format!("{:?}", d.diagnostic))?;
            let c = clock();
            record(
                json!({"formula": formula, "samples": n, "path": "online (monitor)", "cpu_s": c, "msamples_per_s": rate(n, c), "peak_mib": peak_mib(), "held": summary.peak_retained, "counts": summary.counts[0]}),
            );
            for write in [false, true] {
                reset_peak();
                let clock = cpu_s(Instant::now());
                let trace =
                    Trace::for_mission(io::BufReader::new(Csv::new(&cells, n, Vec::new())), m)
                        .map_err(|d| format!("{d:?}"))?;
                let samples = trace.samples(m).map_err(|d| format!("{d:?}"))?;
                let targets =
                    semantics::signal::targets(m, &[s], &[]).map_err(|d| format!("{d:?}"))?;
                let table: SignalTable = semantics::signal::signals(m, &samples, targets)
                    .map_err(|d| format!("{d:?}"))?;
                let mut bytes = Counted(0);
                if write {
                    table
                        .write_csv(trace.time(), &mut bytes)
                        .map_err(|e| e.to_string())?;
                }
                let c = clock();
                let path = if write {
                    "signal (--signal: table + CSV)"
                } else {
                    "signal (table only, no CSV)"
                };
                record(
                    json!({"formula": formula, "samples": n, "path": path, "cpu_s": c, "msamples_per_s": rate(n, c), "peak_mib": peak_mib(), "csv_bytes": bytes.0}),
                );
            }
        }
    }
    let out = std::env::var("MONITOR_JSON").map_or_else(
        |_| common::root().join("target/monitor.json"),
        std::path::PathBuf::from,
    );
    common::write_json(&out, &Value::Array(rows.clone()))?;
    println!("rows written to {}", out.display());
    let t = table(&rows);
    print!("{t}");
    common::publish("monitor", &DOCS, &t, &out)
}

/// A sink that counts the bytes written to it.
struct Counted(usize);

impl io::Write for Counted {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.0 += buf.len();
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}
