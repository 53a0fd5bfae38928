//! Whole closed-loop runs (Algorithm 1) of the paper's specs (`specs/paper.mtl`): wall time of
//! `sim::run`, solves by what ended them (proven within the gap / node limit / time limit /
//! other or failed), branch-and-bound nodes, per-solve median and maximum, N̄ and the
//! cumulative effort, for the default planner and, in the same run, the baselines without the
//! warm start, without the neighbourhood search, and without both.
//!
//! Each solve stops at a node limit, as `mtlc synth` does by default, so everything the table
//! shows except the seconds is the same on any machine: `LOOP_NODES` nodes per solve (default
//! `synth::DEFAULT_NODE_LIMIT`). `LOOP_LIMIT` (seconds) adds a wall-clock limit per solve, off
//! by default: with it the rows depend on the machine's speed and load.
//!
//! Run with `cargo bench --bench closed_loop` (`--features highs` for `LOOP_SOLVER=highs`).
//! Environment: `LOOP_N` horizons, comma-separated (default `8`); `LOOP_SPECS` specs,
//! comma-separated, or `all` (default `s1_phi1`); `LOOP_MISSION` the mission file, relative to
//! the crate root (default `specs/paper.mtl`); `LOOP_SOLVER` `bnb` or `highs` (default `bnb`);
//! `LOOP_VARIANTS` `all` (the four planners, default) or `default`; `LOOP_MARGIN_ON` `all`
//! (default) or `complements` (`--margin-on`, for `specs/paper3d.mtl`). Termination is the settled
//! rule with K = 10, as in docs/experiments.md. The run (date, commit, load average, limits and
//! one row per closed loop) is written as JSON to `LOOP_JSON` (default
//! `target/bench/closed_loop.json`) and the markdown printed is rendered from that JSON:
//! `LOOP_TABLE=file.json cargo bench --bench closed_loop` re-renders it without running
//! anything, and `LOOP_TABLE=a.json,b.json` renders several runs one after the other, each with
//! its caption, from one collection file (`{"runs": [...]}`, which `LOOP_TABLE` reads too);
//! with `BENCH_DOCS=1` the markdown also replaces the text between the `bench:closed_loop`
//! markers of README.md and docs/experiments.md and the collection is copied to
//! `docs/bench/closed_loop.json` (`benches/common`). The target is a whole run under 10 s.

mod common;

use std::path::PathBuf;
use std::time::{Duration, Instant};

use mtlc::ir::SpecId;
use mtlc::milp::encode::MarginScope;
use mtlc::sim::{self, StopCounts, Termination};
use mtlc::synth::{
    DEFAULT_NODE_LIMIT, MissionPlanner, SolverKind, SynthOptions, closed_loop_setup,
};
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

/// The environment a run was made with, as the command line that repeats it.
fn command(run: &Value) -> String {
    let mut env = Vec::new();
    for (key, field) in [
        ("LOOP_MISSION", "mission"),
        ("LOOP_N", "horizons"),
        ("LOOP_SPECS", "specs"),
        ("LOOP_NODES", "node_limit"),
        ("LOOP_LIMIT", "time_limit_s"),
        ("LOOP_SOLVER", "solver"),
        ("LOOP_VARIANTS", "variants"),
        ("LOOP_MARGIN_ON", "margin_on"),
    ] {
        let v = &run[field];
        let text = match v {
            Value::Null => continue,
            Value::String(s) => s.clone(),
            other => other.to_string(),
        };
        env.push(format!("{key}={text}"));
    }
    format!("{} cargo bench --bench closed_loop", env.join(" "))
}

/// The markdown of a run: a caption (when, which commit, the command, the limits) and the table.
fn render(run: &Value) -> String {
    let limits = match run["time_limit_s"].as_f64() {
        Some(t) => format!("{} nodes and {t} s per solve", run["node_limit"]),
        None => format!("{} nodes per solve, no time limit", run["node_limit"]),
    };
    let mut s = format!(
        "Measured {} at commit {} by `{}` ({limits}, gap {}, settled:10; load average {}). \
         Solves are counted by what ended them: proven within the gap / node limit / time limit / \
         other or failed; nodes are the whole run's and the median / largest of one solve.\n\n",
        run["date"].as_str().unwrap_or("?"),
        run["commit"].as_str().unwrap_or("?"),
        command(run),
        run["rel_gap"],
        run["load_average"].as_str().unwrap_or("?"),
    );
    s.push_str(
        "| mission | spec | N | solver | planner | termination | N̄ | solves (proven/node/time/other) | nodes (total; median / max) | effort to N̄ (2-norm) | effort whole run | whole run (s) | per solve median / max (s) | < 10 s |\n\
         |---|---|---:|---|---|---|---:|---|---|---:|---:|---:|---|---|\n",
    );
    let empty = Vec::new();
    for r in run["rows"].as_array().unwrap_or(&empty) {
        let f = |k: &str| r[k].as_f64().unwrap_or(f64::NAN);
        let c = &r["stopped_by"];
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} at {} | {} | {}/{}/{}/{} | {}; {} / {} | {:.2} | {:.2} | {:.2} | {:.3} / {:.3} | {} |\n",
            run["mission"].as_str().unwrap_or("?"),
            r["spec"].as_str().unwrap_or("?"),
            r["horizon"],
            run["solver"].as_str().unwrap_or("?"),
            r["planner"].as_str().unwrap_or("?"),
            r["termination"].as_str().unwrap_or("?"),
            r["last_step"],
            r["n_bar"].as_u64().map_or_else(|| "-".to_owned(), |n| n.to_string()),
            c["proven"],
            c["node_limit"],
            c["time_limit"],
            c["other"],
            r["nodes_total"],
            r["nodes_median"],
            r["nodes_max"],
            f("effort_to_n_bar"),
            f("effort_whole_run"),
            f("wall_s"),
            f("solve_median_s"),
            f("solve_max_s"),
            if f("wall_s") < 10.0 { "yes" } else { "no" },
        ));
    }
    s
}

/// The runs a file holds: one run (an object with `rows`, as the bench writes it) or a
/// collection of runs (`{"runs": [...]}`, as `LOOP_TABLE` with several files publishes it).
fn runs_of(value: &Value, path: &str) -> Result<Vec<Value>, String> {
    if let Some(runs) = value["runs"].as_array() {
        if runs.iter().all(|r| r["rows"].is_array()) {
            return Ok(runs.clone());
        }
    } else if value["rows"].is_array() {
        return Ok(vec![value.clone()]);
    }
    Err(format!(
        "{path}: not a run of this bench (an object with `rows`) nor a collection of runs \
         (an object with `runs`); the list of rows of runs before the node limit is not \
         rendered by this version"
    ))
}

/// One file for several runs, each kept whole with its own caption fields.
fn collection(runs: Vec<Value>) -> Value {
    json!({ "bench": "closed_loop", "runs": runs })
}

fn main() -> Result<(), String> {
    if let Ok(paths) = std::env::var("LOOP_TABLE") {
        let mut runs = Vec::new();
        for path in paths.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            runs.extend(runs_of(&common::read_json(&PathBuf::from(path))?, path)?);
        }
        let t = runs.iter().map(render).collect::<Vec<_>>().join("\n");
        print!("{t}");
        let merged = common::root().join("target/bench/closed_loop_runs.json");
        common::write_json(&merged, &collection(runs))?;
        return common::publish("closed_loop", &DOCS, &t, &merged);
    }
    let mission: String = env_or("LOOP_MISSION", "specs/paper.mtl".to_owned());
    let path = common::root().join(&mission);
    let src = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let horizons_text: String = env_or("LOOP_N", "8".to_owned());
    let horizons: Vec<u32> = horizons_text
        .split(',')
        .filter_map(|n| n.trim().parse().ok())
        .collect();
    let node_limit: u64 = env_or("LOOP_NODES", DEFAULT_NODE_LIMIT);
    let time_limit: Option<f64> = std::env::var("LOOP_LIMIT")
        .ok()
        .map(|v| {
            v.parse()
                .map_err(|_| format!("LOOP_LIMIT={v}: not a number of seconds"))
        })
        .transpose()?;
    let solver_name: String = env_or("LOOP_SOLVER", "bnb".to_owned());
    let solver = match solver_name.as_str() {
        "highs" => SolverKind::Highs,
        "bnb" => SolverKind::Bnb,
        other => return Err(format!("LOOP_SOLVER={other}: not `bnb` or `highs`")),
    };
    let analysed = mtlc::compile(&src).map_err(|d| format!("front end: {d:?}"))?;
    let all: Vec<String> = analysed
        .mission
        .specs
        .iter()
        .map(|s| s.name.value.clone())
        .collect();
    let specs_text: String = env_or("LOOP_SPECS", "s1_phi1".to_owned());
    let specs: Vec<String> = match specs_text.as_str() {
        "all" => all.clone(),
        list => list.split(',').map(|s| s.trim().to_owned()).collect(),
    };
    let variants_text: String = env_or("LOOP_VARIANTS", "all".to_owned());
    let variants: &[(&str, bool, bool)] = if variants_text == "default" {
        &[("default (warm start + LNS)", true, true)]
    } else {
        &[
            ("default (warm start + LNS)", true, true),
            ("no warm start", false, true),
            ("no LNS", true, false),
            ("neither (baseline)", false, false),
        ]
    };
    let margin_on: String = env_or("LOOP_MARGIN_ON", "all".to_owned());
    let margin_scope = match margin_on.as_str() {
        "all" => MarginScope::All,
        "complements" => MarginScope::Complements,
        other => {
            return Err(format!(
                "LOOP_MARGIN_ON={other}: not `all` or `complements`"
            ));
        }
    };
    let defaults = SynthOptions::default();
    let started_run = Instant::now();
    let mut rows = Vec::new();
    for spec_name in &specs {
        let spec = all
            .iter()
            .position(|s| s == spec_name)
            .map(SpecId::from_index)
            .ok_or_else(|| format!("no spec `{spec_name}`"))?;
        for &n in &horizons {
            for &(name, warm_start, lns) in variants {
                let mut opts = SynthOptions {
                    horizon: Some(n),
                    node_limit,
                    time_limit: time_limit.map(Duration::from_secs_f64),
                    solver,
                    warm_start,
                    lns,
                    ..SynthOptions::default()
                };
                opts.encode.margin_scope = margin_scope;
                let mut setup =
                    closed_loop_setup(&analysed, &opts).map_err(|d| format!("{d:?}"))?;
                setup.termination = Termination::Settled { k: 10 };
                let mut planner = MissionPlanner::new(&analysed, spec, opts);
                let started = Instant::now();
                let result = sim::run(&setup, &mut planner).map_err(|d| format!("{d:?}"))?;
                let wall = started.elapsed().as_secs_f64();
                let times: Vec<f64> = result.solves.iter().map(|s| s.seconds).collect();
                let max = times.iter().copied().fold(0.0, f64::max);
                let nodes: Vec<u64> = result.solves.iter().map(|s| s.nodes).collect();
                let failed = result.solves.iter().filter(|s| s.failure.is_some()).count();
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
                    "planner": name,
                    "termination": result.stop.name(),
                    "last_step": result.stop.step(),
                    "n_bar": result.n_bar,
                    "solves": result.solves.len(),
                    "stopped_by": StopCounts::of(&result.solves),
                    "failed": failed,
                    "nodes_total": nodes.iter().sum::<u64>(),
                    "nodes_median": median(nodes.iter().map(|&k| k as f64).collect()),
                    "nodes_max": nodes.iter().copied().max().unwrap_or(0),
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
    let run = json!({
        "bench": "closed_loop",
        "date": common::today(),
        "commit": common::commit(),
        "load_average": common::load_average(),
        "mission": mission,
        "horizons": horizons_text,
        "specs": specs_text,
        "node_limit": node_limit,
        "time_limit_s": time_limit,
        "rel_gap": defaults.rel_gap,
        "solver": solver_name,
        "variants": variants_text,
        "margin_on": margin_on,
        "termination_rule": "settled:10",
        "whole_bench_wall_s": started_run.elapsed().as_secs_f64(),
        "rows": rows,
    });
    common::finish("closed_loop", "LOOP_JSON", &DOCS, &run, render)
}
