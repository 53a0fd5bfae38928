//! Node-limited runs of the built-in solver over several tree paths: the measure search
//! defaults are chosen on (`docs/solver.md`, "Chaotic trees").
//!
//! A node-limited solve repeats on any machine, but it is one path through a chaotic tree: a
//! rounding change near the root gives another tree. Each model therefore runs once per
//! strong-branching iteration limit of `PATHS_ITERATIONS` (default `24,25,26,27`; 25 is the
//! default setting, the others perturb the tree without changing what the search does), at
//! `PATHS_NODES` nodes (default 4000) and gap 1e-4, with the settings of `PATHS_SETTINGS`
//! (`KEY=VALUE` separated by spaces, the keys of `Settings::set`; default none). Models: the
//! six specs of `specs/paper.mtl` at N = 20 and `stlpy_multitarget` at its N = 25 (the models
//! the defaults were chosen on), or `PATHS_MODELS` as `file:spec:N,…`. `PATHS_JOBS` solves run
//! at a time (default 2, one per core: every count is the same at any number).
//!
//! Per run: objective, bound, gap, the node at which the gap first reached 1 % (if it did),
//! strong-branching solves, LP iterations per node, seconds. The table shows per model and path
//! the bound (with the plan) or the node of the 1 % gap, and below it the number of runs within
//! 1 % and the summed gap of the others. The run is written as JSON to `PATHS_JSON` (default
//! `target/bench/paths.json`); `PATHS_TABLE=file.json` re-renders it, and `BENCH_DOCS=1` puts
//! the table between the `bench:paths` markers of docs/solver.md (`benches/common`).

mod common;

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use mtlc::solve::{Settings, solve};
use serde_json::{Value, json};

/// Documents that show the table.
const DOCS: [&str; 1] = ["docs/solver.md"];

/// The models the defaults were chosen on, as `(file, spec, N)`.
const MODELS: [(&str, &str, u32); 7] = [
    ("specs/paper.mtl", "s1_phi1", 20),
    ("specs/paper.mtl", "s1_phi2", 20),
    ("specs/paper.mtl", "s1_phi3", 20),
    ("specs/paper.mtl", "s2_phi1", 20),
    ("specs/paper.mtl", "s2_phi2", 20),
    ("specs/paper.mtl", "s2_phi3", 20),
    ("specs/stlpy_multitarget.mtl", "multitarget", 25),
];

/// One solve of the run.
struct Job {
    file: String,
    spec: String,
    horizon: u32,
    iterations: u64,
}

fn env_text(key: &str, default: &str) -> String {
    std::env::var(key).unwrap_or_else(|_| default.to_owned())
}

fn run_one(job: &Job, settings: &Settings) -> Result<Value, String> {
    let path = common::root().join(&job.file);
    let file = path.to_string_lossy().into_owned();
    let n = job.horizon.to_string();
    let mut err = Vec::new();
    let model = mtlc::cli::emitted_model([file.as_str(), "--spec", &job.spec, "-N", &n], &mut err)
        .map_err(|e| format!("{}: {e:?}: {}", job.spec, String::from_utf8_lossy(&err)))?
        .model;
    let settings = Settings {
        strong_iterations: job.iterations,
        ..settings.clone()
    };
    let o = solve(&model, &settings, None);
    let one = o.reached_gap(0.01).map(|p| p.nodes);
    Ok(json!({
        "file": job.file,
        "spec": job.spec,
        "horizon": job.horizon,
        "strong_iterations": job.iterations,
        "status": o.status.to_string(),
        "objective": o.objective,
        "bound": o.bound,
        "gap": o.gap,
        "node_at_1pc": one,
        "nodes": o.nodes,
        "strong_solves": o.strong_solves,
        "lp_iterations_per_node": o.lp_iterations as f64 / o.nodes.max(1) as f64,
        "seconds": o.time.as_secs_f64(),
    }))
}

/// The markdown of a run: its caption and one row per model, one column per path.
fn render(run: &Value) -> String {
    let empty = Vec::new();
    let rows = run["rows"].as_array().unwrap_or(&empty);
    let mut paths: Vec<u64> = rows
        .iter()
        .filter_map(|r| r["strong_iterations"].as_u64())
        .collect();
    paths.sort_unstable();
    paths.dedup();
    let mut models: Vec<String> = Vec::new();
    for r in rows {
        let name = r["spec"].as_str().unwrap_or("?").to_owned();
        if !models.contains(&name) {
            models.push(name);
        }
    }
    let mut s = format!(
        "Measured {} at commit {} by `{}PATHS_NODES={} PATHS_ITERATIONS={} PATHS_SETTINGS='{}' \
         cargo bench --bench paths` (gap 1e-4; load average {}). Each cell is one path (the \
         strong-branching iteration limit heading its column): the node at which the 1 % gap was \
         proven, or the bound after the node limit with the plan in brackets.\n\n",
        run["date"].as_str().unwrap_or("?"),
        run["commit"].as_str().unwrap_or("?"),
        run["models"]
            .as_str()
            .map_or_else(String::new, |m| format!("PATHS_MODELS={m} ")),
        run["node_limit"],
        run["iterations"].as_str().unwrap_or("?"),
        run["settings"].as_str().unwrap_or(""),
        run["load_average"].as_str().unwrap_or("?"),
    );
    s.push_str("| model |");
    for p in &paths {
        s.push_str(&format!(" {p} |"));
    }
    s.push_str("\n|---|");
    for _ in &paths {
        s.push_str("---:|");
    }
    s.push('\n');
    let (mut within, mut total, mut summed) = (0, 0, 0.0);
    for m in &models {
        s.push_str(&format!("| {m} |"));
        for p in &paths {
            let r = rows.iter().find(|r| {
                r["spec"].as_str() == Some(m) && r["strong_iterations"].as_u64() == Some(*p)
            });
            let cell = match r {
                None => "–".to_owned(),
                Some(r) => {
                    total += 1;
                    match r["node_at_1pc"].as_u64() {
                        Some(node) => {
                            within += 1;
                            format!("1 % at node {node}")
                        }
                        None => {
                            let gap = r["gap"].as_f64().unwrap_or(f64::NAN);
                            summed += 100.0 * gap;
                            format!(
                                "{:.2} ({:.2}; {:.1} %)",
                                r["bound"].as_f64().unwrap_or(f64::NAN),
                                r["objective"].as_f64().unwrap_or(f64::NAN),
                                100.0 * gap
                            )
                        }
                    }
                }
            };
            s.push_str(&format!(" {cell} |"));
        }
        s.push('\n');
    }
    s.push_str(&format!(
        "\n{within} of {total} runs within 1 %; summed gap of the others {summed:.1} points.\n"
    ));
    s
}

fn main() -> Result<(), String> {
    if let Some(done) = common::rerender("paths", "PATHS_TABLE", &DOCS, render) {
        return done;
    }
    let node_limit: u64 = env_text("PATHS_NODES", "4000")
        .parse()
        .map_err(|_| "PATHS_NODES: not a count".to_owned())?;
    let iterations_text = env_text("PATHS_ITERATIONS", "24,25,26,27");
    let iterations: Vec<u64> = iterations_text
        .split(',')
        .map(|v| {
            v.trim()
                .parse()
                .map_err(|_| format!("PATHS_ITERATIONS: `{v}` is not a count"))
        })
        .collect::<Result<_, _>>()?;
    let settings_text = env_text("PATHS_SETTINGS", "");
    let mut settings = Settings {
        node_limit,
        rel_gap: 1e-4,
        ..Settings::default()
    };
    for option in settings_text.split_whitespace() {
        let (key, value) = option
            .split_once('=')
            .ok_or_else(|| format!("PATHS_SETTINGS: `{option}` is not KEY=VALUE"))?;
        settings.set(key, value)?;
    }
    let models_text = std::env::var("PATHS_MODELS").ok();
    let models: Vec<(String, String, u32)> = match &models_text {
        None => MODELS
            .iter()
            .map(|&(f, s, n)| (f.to_owned(), s.to_owned(), n))
            .collect(),
        Some(list) => list
            .split(',')
            .map(|m| {
                let mut parts = m.trim().split(':');
                match (parts.next(), parts.next(), parts.next().map(str::parse)) {
                    (Some(f), Some(s), Some(Ok(n))) => Ok((f.to_owned(), s.to_owned(), n)),
                    _ => Err(format!("PATHS_MODELS: `{m}` is not file:spec:N")),
                }
            })
            .collect::<Result<_, _>>()?,
    };
    let jobs: Vec<Job> = models
        .iter()
        .flat_map(|(f, s, n)| {
            iterations.iter().map(move |&i| Job {
                file: f.clone(),
                spec: s.clone(),
                horizon: *n,
                iterations: i,
            })
        })
        .collect();
    let workers: usize = env_text("PATHS_JOBS", "2")
        .parse()
        .map_err(|_| "PATHS_JOBS: not a count".to_owned())?;
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<Value, String>>>> =
        Mutex::new((0..jobs.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..workers.max(1) {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(job) = jobs.get(k) else { break };
                    let r = run_one(job, &settings);
                    if let Ok(row) = &r {
                        eprintln!("{row}");
                    }
                    results.lock().expect("results")[k] = Some(r);
                }
            });
        }
    });
    let rows: Vec<Value> = results
        .into_inner()
        .map_err(|_| "a solve panicked".to_owned())?
        .into_iter()
        .map(|r| r.unwrap_or_else(|| Err("a job did not run".to_owned())))
        .collect::<Result<_, _>>()?;
    let run = json!({
        "bench": "paths",
        "date": common::today(),
        "commit": common::commit(),
        "load_average": common::load_average(),
        "node_limit": node_limit,
        "iterations": iterations_text,
        "settings": settings_text,
        "models": models_text,
        "rows": rows,
    });
    common::finish("paths", "PATHS_JSON", &DOCS, &run, render)
}
