//! Whole closed-loop runs (Algorithm 1) of Scenario I φ¹ (`specs/paper.mtl`, `s1_phi1`): wall
//! time of `sim::run`, number of solves, per-solve median and maximum, N̄ and the cumulative
//! effort, for the default planner and, in the same run, the baselines without the warm start,
//! without the neighbourhood search, and without both (the solver as it was before either).
//!
//! Run with `cargo bench --bench closed_loop`. `LOOP_N` sets the horizon (default 8),
//! `LOOP_LIMIT` the time limit per solve in seconds (default 10), `LOOP_SPEC` the spec
//! (default `s1_phi1`). Termination is the settled rule with K = 10, as in docs/experiments.md.
//! Prints a markdown table; the target is a whole run under 10 s.

use std::time::{Duration, Instant};

use mtlc::ir::SpecId;
use mtlc::sim::{self, Termination};
use mtlc::synth::{MissionPlanner, SynthOptions, closed_loop_setup};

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

fn main() -> Result<(), String> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/specs/paper.mtl");
    let src = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let n: u32 = env_or("LOOP_N", 8);
    let limit: f64 = env_or("LOOP_LIMIT", 10.0);
    let spec_name: String = env_or("LOOP_SPEC", "s1_phi1".to_owned());
    let analysed = mtlc::compile(&src).map_err(|d| format!("front end: {d:?}"))?;
    let spec = analysed
        .mission
        .specs
        .iter()
        .position(|s| s.name.value == spec_name)
        .map(SpecId::from_index)
        .ok_or_else(|| format!("no spec `{spec_name}`"))?;

    println!("{spec_name}, N = {n}, settled:10, time limit {limit} s per solve");
    println!(
        "| planner | termination | N̄ | solves | failed | whole run (s) | per solve median (s) | per solve max (s) | effort (2-norm) | < 10 s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let variants = [
        ("default (warm start + LNS)", true, true),
        ("no warm start", false, true),
        ("no LNS", true, false),
        ("neither (baseline)", false, false),
    ];
    for (name, warm_start, lns) in variants {
        let opts = SynthOptions {
            horizon: Some(n),
            time_limit: Some(Duration::from_secs_f64(limit)),
            warm_start,
            lns,
            ..SynthOptions::default()
        };
        let mut setup = closed_loop_setup(&analysed, &opts).map_err(|d| format!("{d:?}"))?;
        setup.termination = Termination::Settled { k: 10 };
        let mut planner = MissionPlanner::new(&analysed, spec, opts);
        let started = Instant::now();
        let result = sim::run(&setup, &mut planner).map_err(|d| format!("{d:?}"))?;
        let wall = started.elapsed().as_secs_f64();
        let times: Vec<f64> = result.solves.iter().map(|s| s.seconds).collect();
        let max = times.iter().copied().fold(0.0, f64::max);
        let failed = result
            .solves
            .iter()
            .filter(|s| s.objective.is_none())
            .count();
        println!(
            "| {name} | {} at {} | {} | {} | {failed} | {wall:.2} | {:.3} | {max:.3} | {:.2} | {} |",
            result.stop.name(),
            result.stop.step(),
            result
                .n_bar
                .map_or_else(|| "-".to_owned(), |v| v.to_string()),
            result.solves.len(),
            median(times),
            result.effort_l2,
            if wall < 10.0 { "yes" } else { "no" },
        );
    }
    Ok(())
}
