//! The solver benchmark of issue 10: the built-in solver against HiGHS and Gurobi on the models
//! `mtlc emit` writes (what `mtlc synth` solves at step 0).
//!
//! Models: the six specs of `specs/paper.mtl` at ℓ = 0, N = 20; `specs/reach_avoid.mtl` and
//! `specs/patrol.mtl` (spec `patrol`) at their own horizons; the stlpy suite `specs/stlpy_*.mtl`
//! at theirs. Each is built by [`mtlc::cli::emitted_model`] with the default options (the
//! mission's objective, polyhedral distances, standard encoding).
//!
//! Per model the built-in solver runs once with gap 1e-4 and the time limit: binaries, rows,
//! variables, time to the first plan, to a proven 1 % gap (the first `Outcome::progress` entry
//! at or below it) and to 1e-4, nodes, nodes per second, LP iterations per node, objective,
//! bound, gap, status, and the largest absolute violation of a bound, row or integrality at its
//! point (`milp::encode::check::check_point`). In the same run
//! every model is written as MPS to a temporary folder and solved by HiGHS and Gurobi (1 thread,
//! gap 1e-4, the same limit) through `shared/bench/peer_solvers.py` (found beside the
//! repository or one of its parents, or `MTLC_PEER_SCRIPT`) with `MTLC_PEER_PYTHON` (default
//! `python3`), which needs `highspy` and `gurobipy`; HiGHS's first plan is timed by a second
//! HiGHS run stopped at its first improving solution (`mip_max_improving_sols = 1`). A missing
//! Python, package or script is said, and the built-in rows are printed alone.
//!
//! Environment: `PAPER_MODELS=s1_phi1,patrol` restricts the models, `PAPER_LIMIT` is the time
//! limit per solve in seconds (default 60), `PAPER_JSON` the output (default
//! `target/bench/paper.json`). `PAPER_TABLE=file.json` re-renders the tables of a run without
//! solving; `BENCH_DOCS=1` puts them between the `bench:paper` markers of README.md and
//! docs/solver.md (`benches/common`).

mod common;

use std::path::PathBuf;
use std::process::Command;
use std::time::Duration;

use mtlc::milp::Model;
use mtlc::milp::encode::check::check_point;
use mtlc::milp::mps::to_mps;
use mtlc::solve::{Outcome, Settings, Status, solve};
use serde_json::{Map, Value, json};

/// A benchmark model: its name, mission file, spec and horizon (`None`: the mission's `N`).
struct Case {
    name: &'static str,
    file: &'static str,
    spec: &'static str,
    horizon: Option<u32>,
}

const fn case(
    name: &'static str,
    file: &'static str,
    spec: &'static str,
    horizon: Option<u32>,
) -> Case {
    Case {
        name,
        file,
        spec,
        horizon,
    }
}

const CASES: [Case; 14] = [
    case("s1_phi1", "paper.mtl", "s1_phi1", Some(20)),
    case("s1_phi2", "paper.mtl", "s1_phi2", Some(20)),
    case("s1_phi3", "paper.mtl", "s1_phi3", Some(20)),
    case("s2_phi1", "paper.mtl", "s2_phi1", Some(20)),
    case("s2_phi2", "paper.mtl", "s2_phi2", Some(20)),
    case("s2_phi3", "paper.mtl", "s2_phi3", Some(20)),
    case("reach_avoid", "reach_avoid.mtl", "reach_avoid", None),
    case("patrol", "patrol.mtl", "patrol", None),
    case(
        "stlpy_reach_avoid",
        "stlpy_reach_avoid.mtl",
        "reach_avoid",
        None,
    ),
    case("stlpy_either_or", "stlpy_either_or.mtl", "either_or", None),
    case(
        "stlpy_narrow_passage",
        "stlpy_narrow_passage.mtl",
        "narrow_passage",
        None,
    ),
    case(
        "stlpy_multitarget",
        "stlpy_multitarget.mtl",
        "multitarget",
        None,
    ),
    case(
        "stlpy_door_puzzle",
        "stlpy_door_puzzle.mtl",
        "door_puzzle",
        None,
    ),
    case(
        "stlpy_stepping_stones",
        "stlpy_stepping_stones.mtl",
        "stepping_stones",
        None,
    ),
];

/// The relative gap every solver is asked for.
const GAP: f64 = 1e-4;

/// Documents that show the tables.
const DOCS: [&str; 2] = ["README.md", "docs/solver.md"];

/// HiGHS until its first improving solution, 1 thread: one JSON line per MPS file argument.
const HIGHS_FIRST: &str = r#"
import json, os, sys, time, highspy
limit = float(sys.argv[1])
for path in sys.argv[2:]:
    sys.stdout.flush(); saved = os.dup(1); null = os.open(os.devnull, os.O_WRONLY); os.dup2(null, 1)
    h = highspy.Highs()
    os.dup2(saved, 1); os.close(null); os.close(saved)
    for k, v in (("output_flag", False), ("threads", 1), ("time_limit", limit),
                 ("mip_max_improving_sols", 1)):
        h.setOptionValue(k, v)
    h.readModel(path)
    t = time.perf_counter(); h.run(); dt = time.perf_counter() - t
    ok = h.getInfo().primal_solution_status == 2
    print(json.dumps(dict(model=os.path.basename(path), seconds=round(dt, 4) if ok else None,
                          status=h.modelStatusToString(h.getModelStatus()))), flush=True)
"#;

/// The model `mtlc emit` writes for `c`, and its horizon.
fn build(c: &Case) -> Result<(Model, usize), String> {
    let file = common::root().join("specs").join(c.file);
    let mut args = vec![
        file.to_string_lossy().into_owned(),
        "--spec".to_owned(),
        c.spec.to_owned(),
    ];
    if let Some(n) = c.horizon {
        args.extend(["-N".to_owned(), n.to_string()]);
    }
    let mut err = Vec::new();
    mtlc::cli::emitted_model(&args, &mut err)
        .map(|e| (e.model, e.x.len()))
        .map_err(|e| format!("{}: {e:?}\n{}", c.name, String::from_utf8_lossy(&err)))
}

/// The built-in solver's measurements on `model`.
fn builtin(model: &Model, limit: Duration) -> Value {
    let settings = Settings {
        rel_gap: GAP,
        time_limit: Some(limit),
        ..Settings::default()
    };
    let out: Outcome = solve(model, &settings, None);
    let seconds = out.time.as_secs_f64();
    let optimal = out.status == Status::Optimal;
    let one_percent = out.reached_gap(0.01).map(|p| p.seconds);
    let max_violation = out.x.as_deref().map(|x| {
        check_point(model, x, 0.0)
            .iter()
            .map(|v| v.amount)
            .fold(0.0, f64::max)
    });
    let per_node = |v: u64| (out.nodes > 0).then(|| v as f64 / out.nodes as f64);
    json!({
        "status": out.status.to_string(),
        "objective": out.x.is_some().then_some(out.objective),
        "bound": out.bound.is_finite().then_some(out.bound),
        "gap": out.x.is_some().then_some(out.gap),
        "seconds": seconds,
        "nodes": out.nodes,
        "heuristic_solves": out.heuristic_solves,
        "lp_iterations": out.lp_iterations,
        "first_plan_s": out.time_to_first_incumbent.map(|d| d.as_secs_f64()),
        "gap_1pc_s": one_percent,
        "optimal_s": optimal.then_some(seconds),
        "nodes_per_s": out.nodes as f64 / seconds.max(1e-9),
        "lp_iterations_per_node": per_node(out.lp_iterations),
        "max_violation": max_violation,
    })
}

/// The peer solvers available: the Python, the script, the solvers it can run, and notes on
/// what is missing.
struct Peers {
    python: String,
    script: Option<PathBuf>,
    solvers: Vec<&'static str>,
    notes: Vec<String>,
}

fn find_script() -> Option<PathBuf> {
    if let Ok(p) = std::env::var("MTLC_PEER_SCRIPT") {
        return Some(PathBuf::from(p));
    }
    let root = common::root();
    root.ancestors()
        .map(|a| a.join("shared/bench/peer_solvers.py"))
        .find(|p| p.is_file())
}

fn peers() -> Peers {
    let python = std::env::var("MTLC_PEER_PYTHON").unwrap_or_else(|_| "python3".to_owned());
    let mut notes = Vec::new();
    let script = find_script();
    if script.is_none() {
        notes.push(
            "no shared/bench/peer_solvers.py beside the repository (set MTLC_PEER_SCRIPT)"
                .to_owned(),
        );
    }
    let mut solvers = Vec::new();
    for (solver, package) in [("highs", "highspy"), ("gurobi", "gurobipy")] {
        let ran = Command::new(&python)
            .args(["-c", &format!("import {package}")])
            .output();
        match ran {
            Err(e) => {
                notes.push(format!(
                    "cannot run `{python}` ({e}); set MTLC_PEER_PYTHON to a Python with highspy and gurobipy"
                ));
                break;
            }
            Ok(o) if o.status.success() => solvers.push(solver),
            Ok(_) => notes.push(format!(
                "`{python}` has no `{package}` (pip install {package}): no {solver} column"
            )),
        }
    }
    Peers {
        python,
        script,
        solvers,
        notes,
    }
}

/// Runs `python args…` and returns its stdout's JSON lines keyed by their `model` field.
fn json_lines(python: &str, args: &[String]) -> Result<Vec<Value>, String> {
    let out = Command::new(python)
        .args(args)
        .output()
        .map_err(|e| format!("{python}: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "{python} {}: {}",
            args.first().map_or("", String::as_str),
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| serde_json::from_str(l).map_err(|e| format!("{l}: {e}")))
        .collect()
}

/// Solves the MPS files with the peers; per file name, per solver, its JSON object.
fn run_peers(
    peers: &Peers,
    files: &[PathBuf],
    limit: Duration,
) -> Result<Map<String, Value>, String> {
    let mut by_model = Map::new();
    let (Some(script), false) = (&peers.script, peers.solvers.is_empty()) else {
        return Ok(by_model);
    };
    let paths: Vec<String> = files
        .iter()
        .map(|f| f.to_string_lossy().into_owned())
        .collect();
    let mut args = vec![
        script.to_string_lossy().into_owned(),
        "--time-limit".to_owned(),
        limit.as_secs_f64().to_string(),
        "--gap".to_owned(),
        GAP.to_string(),
        "--solvers".to_owned(),
        peers.solvers.join(","),
    ];
    args.extend(paths.iter().cloned());
    for r in json_lines(&peers.python, &args)? {
        let (Some(model), Some(solver)) = (r["model"].as_str(), r["solver"].as_str()) else {
            continue;
        };
        let entry = by_model
            .entry(model.to_owned())
            .or_insert_with(|| json!({}));
        entry[solver] = r.clone();
    }
    if peers.solvers.contains(&"highs") {
        let mut args = vec![
            "-c".to_owned(),
            HIGHS_FIRST.to_owned(),
            limit.as_secs_f64().to_string(),
        ];
        args.extend(paths);
        for r in json_lines(&peers.python, &args)? {
            if let Some(model) = r["model"].as_str()
                && let Some(entry) = by_model.get_mut(model)
            {
                entry["highs"]["first_solution_s"] = r["seconds"].clone();
            }
        }
    }
    Ok(by_model)
}

/// Today's date (UTC) as YYYY-MM-DD.
fn num(v: &Value, digits: usize) -> String {
    v.as_f64()
        .map_or_else(|| "–".to_owned(), |x| format!("{x:.digits$}"))
}

/// `a / b` as a ratio, or `–`.
fn ratio(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) if b > 0.0 => Some(a / b),
        _ => None,
    }
}

/// The target comparison cell: the ratio and whether it meets the target (`at_most`: the
/// ratio must be ≤ 1, else ≥ 1); `missing` when the built-in side has no value.
fn target(r: Option<f64>, at_most: bool, missing: &str) -> String {
    match r {
        None => missing.to_owned(),
        Some(r) => {
            let met = if at_most { r <= 1.0 } else { r >= 1.0 };
            format!("{r:.2}× {}", if met { "met" } else { "**not met**" })
        }
    }
}

/// Whether two [bound, objective] intervals intersect (within 1e-6 relative).
fn consistent(a: &Value, b: &Value) -> &'static str {
    let get = |v: &Value, k: &str| v[k].as_f64();
    match (
        get(a, "objective"),
        get(a, "bound"),
        get(b, "objective"),
        get(b, "bound"),
    ) {
        (Some(ao), ab, Some(bo), bb) => {
            let tol = 1e-6 * ao.abs().max(bo.abs()).max(1.0);
            let lo_a = ab.unwrap_or(f64::NEG_INFINITY);
            let lo_b = bb.unwrap_or(f64::NEG_INFINITY);
            if lo_a <= bo + tol && lo_b <= ao + tol {
                "yes"
            } else {
                "**no**"
            }
        }
        _ => "–",
    }
}

/// The markdown of a run: a caption, the built-in table, the peer table with the targets.
fn render(run: &Value) -> String {
    let limit = run["time_limit_s"].as_f64().unwrap_or(f64::NAN);
    let models = run["models"].as_array().cloned().unwrap_or_default();
    let names: Vec<&str> = models.iter().filter_map(|m| m["name"].as_str()).collect();
    let selection = if names.len() == CASES.len() {
        String::new()
    } else {
        format!("PAPER_MODELS={} ", names.join(","))
    };
    let mut s = format!(
        "Measured {} at commit {} by `{selection}PAPER_LIMIT={limit} cargo bench --bench paper` \
         ({limit} s per solve, gap 1e-4, 1 thread each; load average {}). Peers: {}.\n\n",
        run["date"].as_str().unwrap_or("?"),
        run["commit"].as_str().unwrap_or("?"),
        run["load_average"].as_str().unwrap_or("?"),
        run["peers"].as_str().unwrap_or("?"),
    );
    s.push_str(
        "| model | N | binaries | rows | vars | built-in status | first plan (s) | 1 % gap (s) | 1e-4 (s) | nodes | nodes/s | LP it./node | objective | bound | gap | point within 1e-6 |\n\
         |---|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|\n",
    );
    for m in &models {
        let b = &m["builtin"];
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            m["name"].as_str().unwrap_or("?"),
            m["horizon"],
            m["binaries"],
            m["rows"],
            m["vars"],
            b["status"].as_str().unwrap_or("?"),
            num(&b["first_plan_s"], 2),
            num(&b["gap_1pc_s"], 2),
            num(&b["optimal_s"], 2),
            b["nodes"],
            num(&b["nodes_per_s"], 0),
            num(&b["lp_iterations_per_node"], 1),
            num(&b["objective"], 2),
            num(&b["bound"], 2),
            b["gap"]
                .as_f64()
                .map_or_else(|| "–".to_owned(), |g| format!("{:.2} %", 100.0 * g)),
            match b["max_violation"].as_f64() {
                Some(v) if v <= 1e-6 => "yes".to_owned(),
                Some(v) => format!("**no** ({v:.1e})"),
                None => "–".to_owned(),
            },
        ));
    }
    s.push_str(
        "\n| model | Gurobi status | Gurobi optimal (s) | Gurobi objective | HiGHS status | HiGHS optimal (s) | HiGHS nodes/s | HiGHS first plan (s) | HiGHS objective | built-in 1 % gap ÷ Gurobi optimal | built-in nodes/s ÷ HiGHS's | built-in first plan ÷ HiGHS's | built-in and HiGHS consistent |\n\
         |---|---|---:|---:|---|---:|---:|---:|---:|---|---|---|---|\n",
    );
    for m in &models {
        let (b, g, h) = (&m["builtin"], &m["gurobi"], &m["highs"]);
        let optimal_s = |p: &Value| {
            (p["status"].as_str() == Some("Optimal"))
                .then(|| p["seconds"].as_f64())
                .flatten()
        };
        let highs_rate = match (h["nodes"].as_f64(), h["seconds"].as_f64()) {
            (Some(n), Some(t)) if t > 0.0 => Some(n / t),
            _ => None,
        };
        let not_reached = format!("not reached in {limit} s");
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            m["name"].as_str().unwrap_or("?"),
            g["status"].as_str().unwrap_or("–"),
            optimal_s(g).map_or_else(|| "–".to_owned(), |t| format!("{t:.2}")),
            num(&g["objective"], 2),
            h["status"].as_str().unwrap_or("–"),
            optimal_s(h).map_or_else(|| "–".to_owned(), |t| format!("{t:.2}")),
            highs_rate.map_or_else(|| "–".to_owned(), |r| format!("{r:.0}")),
            num(&h["first_solution_s"], 2),
            num(&h["objective"], 2),
            match optimal_s(g) {
                None => "–".to_owned(),
                Some(t) => target(ratio(b["gap_1pc_s"].as_f64(), Some(t)), true, &not_reached),
            },
            highs_rate.map_or_else(
                || "–".to_owned(),
                |r| target(ratio(b["nodes_per_s"].as_f64(), Some(r)), false, "–")
            ),
            match h["first_solution_s"].as_f64() {
                None => "–".to_owned(),
                Some(t) => target(ratio(b["first_plan_s"].as_f64(), Some(t)), true, "no plan"),
            },
            consistent(b, h),
        ));
    }
    s
}

fn main() -> Result<(), String> {
    if let Some(done) = common::rerender("paper", "PAPER_TABLE", &DOCS, render) {
        return done;
    }
    let limit = Duration::from_secs_f64(
        std::env::var("PAPER_LIMIT")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(60.0),
    );
    let chosen: Vec<&Case> = match std::env::var("PAPER_MODELS") {
        Err(_) => CASES.iter().collect(),
        Ok(list) => list
            .split(',')
            .map(|n| {
                CASES
                    .iter()
                    .find(|c| c.name == n.trim())
                    .ok_or_else(|| format!("no model `{n}` (known: {})", names()))
            })
            .collect::<Result<_, _>>()?,
    };
    let peers = peers();
    for note in &peers.notes {
        println!("peers: {note}");
    }
    let dir = std::env::temp_dir().join(format!("mtlc-bench-paper-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    println!(
        "{} models, {} s per solve, gap {GAP}; MPS files in {}",
        chosen.len(),
        limit.as_secs_f64(),
        dir.display()
    );
    let mut rows = Vec::new();
    let mut files = Vec::new();
    for c in &chosen {
        let (model, horizon) = build(c)?;
        let file = dir.join(format!("{}.mps", c.name));
        let mps = to_mps(&model, c.name).map_err(|d| format!("{}: {}", c.name, d.message))?;
        std::fs::write(&file, mps).map_err(|e| format!("{}: {e}", file.display()))?;
        files.push(file);
        let row = json!({
            "name": c.name,
            "file": format!("specs/{}", c.file),
            "spec": c.spec,
            "horizon": horizon,
            "vars": model.vars.len(),
            "binaries": model.n_binaries(),
            "rows": model.rows.len(),
            "nonzeros": model.n_nonzeros(),
            "builtin": builtin(&model, limit),
        });
        println!("{row}");
        rows.push(row);
    }
    let by_model = run_peers(&peers, &files, limit)?;
    for row in &mut rows {
        let key = format!("{}.mps", row["name"].as_str().unwrap_or("?"));
        for solver in ["highs", "gurobi"] {
            row[solver] = by_model
                .get(&key)
                .map_or(Value::Null, |e| e[solver].clone());
        }
    }
    // The MPS files are only the peers' input.
    std::fs::remove_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let peer_text = if peers.solvers.is_empty() {
        format!("none ({})", peers.notes.join("; "))
    } else {
        let mut t = format!("{} via `{}`", peers.solvers.join(" and "), peers.python);
        if !peers.notes.is_empty() {
            t.push_str(&format!(" ({})", peers.notes.join("; ")));
        }
        t
    };
    let run = json!({
        "bench": "paper",
        "date": common::today(),
        "commit": common::commit(),
        "load_average": common::load_average(),
        "time_limit_s": limit.as_secs_f64(),
        "rel_gap": GAP,
        "peers": peer_text,
        "models": rows,
    });
    common::finish("paper", "PAPER_JSON", &DOCS, &run, render)
}

fn names() -> String {
    CASES.iter().map(|c| c.name).collect::<Vec<_>>().join(", ")
}
