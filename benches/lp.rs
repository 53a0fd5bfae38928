//! The node LP engine alone: warm re-solves of the paper's relaxations after binary fixings.
//!
//! Run with `cargo bench --bench lp` (`BENCH_DOCS=1` also writes `docs/bench/lp.json` and the
//! table in `docs/solver.md`). For each model the same deterministic sequence of bound changes
//! is solved by the built-in dual simplex (warm, from the previous basis, as the tree does) and,
//! as the baseline in the same run, by Clarabel (each solve cold, as the tree did before the
//! simplex). A sequence is a dive: every step fixes one more random binary to a random side,
//! and every eighth step starts a new dive from the root bounds. Times are the thread's CPU
//! time (`/proc/thread-self/schedstat`; wall time where that file is missing).

mod common;

use std::time::Instant;

use mtlc::milp::{Model, VarKind};
use mtlc::solve::clarabel::ClarabelRelaxation;
use mtlc::solve::lp::Simplex;
use mtlc::solve::presolve::presolve;
use mtlc::solve::relaxation::{RelaxStatus, Relaxation};
use serde_json::{Value, json};

/// (name, spec file, spec, horizon).
const MODELS: [(&str, &str, &str, u32); 3] = [
    ("s1_phi1", "paper.mtl", "s1_phi1", 20),
    ("s2_phi1", "paper.mtl", "s2_phi1", 20),
    ("reach_avoid", "reach_avoid.mtl", "reach_avoid", 40),
];

/// Warm simplex solves per model, and how many of them Clarabel repeats.
const SOLVES: usize = 2000;
const BASELINE_SOLVES: usize = 100;

const DOCS: [&str; 1] = ["docs/solver.md"];

/// CPU seconds of this thread so far.
fn cpu_seconds(start: Instant) -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or_else(|| start.elapsed().as_secs_f64(), |ns| ns * 1e-9)
}

fn model(file: &str, spec: &str, horizon: u32) -> Result<Model, String> {
    let path = common::root().join("specs").join(file);
    let args = [
        path.to_string_lossy().into_owned(),
        "--spec".to_owned(),
        spec.to_owned(),
        "-N".to_owned(),
        horizon.to_string(),
    ];
    let mut err = Vec::new();
    let emitted = mtlc::cli::emitted_model(&args, &mut err)
        .map_err(|e| format!("{spec}: {e:?}\n{}", String::from_utf8_lossy(&err)))?;
    Ok(presolve(&emitted.model, true, false)?.model)
}

/// The bound sequence: `SOLVES` (lo, hi) pairs.
fn sequence(m: &Model) -> Vec<(Vec<f64>, Vec<f64>)> {
    let lo: Vec<f64> = m.vars.iter().map(|v| v.lo).collect();
    let hi: Vec<f64> = m.vars.iter().map(|v| v.hi).collect();
    let bins: Vec<usize> = (0..m.vars.len())
        .filter(|&j| m.vars[j].kind == VarKind::Binary && m.vars[j].lo < m.vars[j].hi)
        .collect();
    let mut state = 0x853c_49e6_748f_ea9bu64;
    let (mut l, mut h) = (lo.clone(), hi.clone());
    let mut out = Vec::with_capacity(SOLVES);
    for k in 0..SOLVES {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        if k % 8 == 0 {
            l.clone_from(&lo);
            h.clone_from(&hi);
        }
        if !bins.is_empty() {
            let j = bins[(state >> 33) as usize % bins.len()];
            let v = ((state >> 20) & 1) as f64;
            l[j] = v;
            h[j] = v;
        }
        out.push((l.clone(), h.clone()));
    }
    out
}

fn measure(name: &str, m: &Model) -> Result<Value, String> {
    let seq = sequence(m);
    let start = Instant::now();
    let mut simplex = Simplex::new(m)?;
    let mut agree = 0usize;
    let mut statuses = [0usize; 3];
    let t0 = cpu_seconds(start);
    let mut objectives = Vec::with_capacity(SOLVES);
    for (l, h) in &seq {
        let r = simplex.solve(l, h);
        statuses[match r.status {
            RelaxStatus::Optimal => 0,
            RelaxStatus::Infeasible => 1,
            _ => 2,
        }] += 1;
        objectives.push((r.status, r.objective));
    }
    let simplex_s = cpu_seconds(start) - t0;
    let stats = simplex.stats();
    let mut clarabel =
        ClarabelRelaxation::new(m, 1e-8, 200).map_err(|d| format!("{name}: {d:?}"))?;
    let t1 = cpu_seconds(start);
    for ((l, h), (status, objective)) in seq.iter().zip(&objectives).take(BASELINE_SOLVES) {
        let objective = *objective;
        let r = clarabel.solve(l, h);
        let same = r.status == *status
            && (*status != RelaxStatus::Optimal
                || (r.objective - objective).abs() <= 1e-5 * (1.0 + objective.abs()));
        agree += usize::from(same);
    }
    let clarabel_s = cpu_seconds(start) - t1;
    let per_solve = simplex_s / SOLVES as f64;
    let baseline_per_solve = clarabel_s / BASELINE_SOLVES as f64;
    Ok(json!({
        "model": name,
        "vars": m.vars.len(),
        "rows": m.rows.len(),
        "solves": SOLVES,
        "optimal": statuses[0],
        "infeasible": statuses[1],
        "other": statuses[2],
        "iterations": stats.iterations,
        "refactors": stats.refactors,
        "recoveries": stats.recoveries,
        "simplex_cpu_s": simplex_s,
        "us_per_iteration": simplex_s * 1e6 / stats.iterations.max(1) as f64,
        "ms_per_solve": per_solve * 1e3,
        "baseline_solves": BASELINE_SOLVES,
        "baseline_agree": agree,
        "clarabel_ms_per_solve": baseline_per_solve * 1e3,
        "speedup": baseline_per_solve / per_solve.max(1e-12),
    }))
}

fn render(run: &Value) -> String {
    let mut t = format!(
        "Measured by `cargo bench --bench lp` at {} ({}); CPU time of the solving thread.\n\n",
        run["commit"].as_str().unwrap_or("?"),
        run["date"].as_str().unwrap_or("?"),
    );
    t.push_str(
        "| model | vars × rows | warm solves | iterations per solve | µs per iteration | refactorisations | recoveries | simplex ms per solve | Clarabel ms per solve (cold, same bounds) | speed-up | statuses agree |\n",
    );
    t.push_str("|---|---|---|---|---|---|---|---|---|---|---|\n");
    for r in run["models"].as_array().into_iter().flatten() {
        let f = |k: &str| r[k].as_f64().unwrap_or(f64::NAN);
        t.push_str(&format!(
            "| {} | {} × {} | {} | {:.1} | {:.1} | {} | {} | {:.3} | {:.2} | {:.0}× | {}/{} |\n",
            r["model"].as_str().unwrap_or("?"),
            r["vars"],
            r["rows"],
            r["solves"],
            f("iterations") / f("solves"),
            f("us_per_iteration"),
            r["refactors"],
            r["recoveries"],
            f("ms_per_solve"),
            f("clarabel_ms_per_solve"),
            f("speedup"),
            r["baseline_agree"],
            r["baseline_solves"],
        ));
    }
    t
}

fn main() -> Result<(), String> {
    let mut rows = Vec::new();
    for (name, file, spec, horizon) in MODELS {
        let m = model(file, spec, horizon)?;
        let row = measure(name, &m)?;
        println!("{row}");
        rows.push(row);
    }
    let run = json!({
        "bench": "lp",
        "commit": common::commit(),
        "date": common::today(),
        "models": rows,
    });
    let out = common::root().join("target/bench/lp.json");
    common::write_json(&out, &run)?;
    let table = render(&run);
    print!("{table}");
    common::publish("lp", &DOCS, &table, &out)
}
