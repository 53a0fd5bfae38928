//! Whole closed-loop runs (Algorithm 1) of the paper's specs (`specs/paper.mtl`): wall time of
//! `sim::run`, solves (proven within the gap / stopped at a limit / failed), per-solve median
//! and maximum, N̄ and the cumulative effort, for the default planner and, in the same run, the
//! baselines without the warm start, without the neighbourhood search, and without both.
//!
//! Run with `cargo bench --bench closed_loop` (`--features highs` for `LOOP_SOLVER=highs`).
//! Environment: `LOOP_N` horizons, comma-separated (default `8`); `LOOP_SPECS` specs,
//! comma-separated, or `all` (default `s1_phi1`); `LOOP_LIMIT` seconds per solve (default 10);
//! `LOOP_SOLVER` `bnb` or `highs` (default `bnb`); `LOOP_VARIANTS` `all` (the four planners,
//! default) or `default`. Termination is the settled rule with K = 10, as in
//! docs/experiments.md. Every row is written as JSON to `LOOP_JSON` (default
//! `target/closed_loop.json`) and the markdown table printed is rendered from that JSON:
//! `LOOP_TABLE=file.json cargo bench --bench closed_loop` re-renders a table without running
//! anything; with `BENCH_DOCS=1` the table also replaces the one between the
//! `bench:closed_loop` markers of README.md and docs/experiments.md (`benches/common`). The
//! target is a whole run under 10 s.

mod common;

use std::path::PathBuf;
use std::time::{Duration, Instant};

use mtlc::ir::SpecId;
use mtlc::sim::{self, Termination};
use mtlc::synth::{MissionPlanner, SolverKind, SynthOptions, closed_loop_setup};
use serde_json::{Value, json};

fn env_or<T: std::str::FromStr>(key: &str, default: T) -> T {
    std::env::var(key)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Documents that show the table.
const DOCS: [&str; 2] = ["README.md", "docs/experiments.md"];

/// The markdown table of the JSON rows.
fn table(rows: &[Value]) -> String {
    let mut s = String::from(
        "| spec | N | solver | planner | termination | N̄ | solves (proven/limited/failed) | whole run (s) | per solve median / max (s) | effort to N̄ (2-norm) | effort whole run | < 10 s |\n|---|---:|---|---|---|---:|---|---:|---|---:|---:|---|\n",
    );
    for r in rows {
        let f = |k: &str| r[k].as_f64().unwrap_or(f64::NAN);
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} at {} | {} | {}/{}/{} | {:.2} | {:.3} / {:.3} | {:.2} | {:.2} | {} |\n",
            r["spec"].as_str().unwrap_or("?"),
            r["horizon"],
            r["solver"].as_str().unwrap_or("?"),
            r["planner"].as_str().unwrap_or("?"),
            r["termination"].as_str().unwrap_or("?"),
            r["last_step"],
            r["n_bar"].as_u64().map_or_else(|| "-".to_owned(), |n| n.to_string()),
            r["proven"],
            r["limited"],
            r["failed"],
            f("wall_s"),
            f("solve_median_s"),
            f("solve_max_s"),
            f("effort_to_n_bar"),
            f("effort_whole_run"),
            if f("wall_s") < 10.0 { "yes" } else { "no" },
        ));
    }
    s
}

fn main() -> Result<(), String> {
    if let Ok(path) = std::env::var("LOOP_TABLE") {
        let path = PathBuf::from(path);
        let rows = common::read_json(&path)?;
        let rows = rows.as_array().ok_or("the JSON is not a list of rows")?;
        let t = table(rows);
        print!("{t}");
        return common::publish("closed_loop", &DOCS, &t, &path);
    }
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/specs/paper.mtl");
    let src = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let horizons: Vec<u32> = env_or("LOOP_N", "8".to_owned())
        .split(',')
        .filter_map(|n| n.trim().parse().ok())
        .collect();
    let limit: f64 = env_or("LOOP_LIMIT", 10.0);
    let solver_name: String = env_or("LOOP_SOLVER", "bnb".to_owned());
    let solver = match solver_name.as_str() {
        "highs" => SolverKind::Highs,
        _ => SolverKind::Bnb,
    };
    let analysed = mtlc::compile(&src).map_err(|d| format!("front end: {d:?}"))?;
    let all: Vec<String> = analysed
        .mission
        .specs
        .iter()
        .map(|s| s.name.value.clone())
        .collect();
    let specs: Vec<String> = match env_or("LOOP_SPECS", "s1_phi1".to_owned()).as_str() {
        "all" => all.clone(),
        list => list.split(',').map(|s| s.trim().to_owned()).collect(),
    };
    let variants: &[(&str, bool, bool)] = if env_or("LOOP_VARIANTS", "all".to_owned()) == "default"
    {
        &[("default (warm start + LNS)", true, true)]
    } else {
        &[
            ("default (warm start + LNS)", true, true),
            ("no warm start", false, true),
            ("no LNS", true, false),
            ("neither (baseline)", false, false),
        ]
    };
    let mut rows = Vec::new();
    for spec_name in &specs {
        let spec = all
            .iter()
            .position(|s| s == spec_name)
            .map(SpecId::from_index)
            .ok_or_else(|| format!("no spec `{spec_name}`"))?;
        for &n in &horizons {
            for &(name, warm_start, lns) in variants {
                let opts = SynthOptions {
                    horizon: Some(n),
                    time_limit: Some(Duration::from_secs_f64(limit)),
                    solver,
                    warm_start,
                    lns,
                    ..SynthOptions::default()
                };
                let mut setup =
                    closed_loop_setup(&analysed, &opts).map_err(|d| format!("{d:?}"))?;
                setup.termination = Termination::Settled { k: 10 };
                let mut planner = MissionPlanner::new(&analysed, spec, opts);
                let started = Instant::now();
                let result = sim::run(&setup, &mut planner).map_err(|d| format!("{d:?}"))?;
                let wall = started.elapsed().as_secs_f64();
                let times: Vec<f64> = result.solves.iter().map(|s| s.seconds).collect();
                let max = times.iter().copied().fold(0.0, f64::max);
                let failed = result.solves.iter().filter(|s| s.failure.is_some()).count();
                let proven = result
                    .solves
                    .iter()
                    .filter(|s| s.status == "optimal")
                    .count();
                let u_cols: Vec<usize> = result
                    .meta
                    .relay_inputs
                    .iter()
                    .filter_map(|u| result.trace.column_index(&format!("relay.u.{u}")))
                    .collect();
                let whole: f64 = result
                    .trace
                    .rows()
                    .iter()
                    .map(|r| u_cols.iter().map(|&j| r[j] * r[j]).sum::<f64>().sqrt())
                    .sum();
                let row = json!({
                    "spec": spec_name,
                    "horizon": n,
                    "solver": solver_name,
                    "time_limit_s": limit,
                    "planner": name,
                    "termination": result.stop.name(),
                    "last_step": result.stop.step(),
                    "n_bar": result.n_bar,
                    "solves": result.solves.len(),
                    "proven": proven,
                    "limited": result.solves.len() - proven - failed,
                    "failed": failed,
                    "wall_s": wall,
                    "solve_median_s": median(times),
                    "solve_max_s": max,
                    "effort_to_n_bar": result.effort_l2,
                    "effort_whole_run": whole,
                });
                eprintln!("{row}");
                rows.push(row);
            }
        }
    }
    let out = std::env::var("LOOP_JSON").map_or_else(
        |_| common::root().join("target/closed_loop.json"),
        PathBuf::from,
    );
    common::write_json(&out, &Value::Array(rows.clone()))?;
    println!(
        "rows written to {}; limit {limit} s per solve, settled:10",
        out.display()
    );
    let t = table(&rows);
    print!("{t}");
    common::publish("closed_loop", &DOCS, &t, &out)
}
