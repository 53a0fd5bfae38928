//! Solver diagnostics: one emitted model solved by the built-in solver at a node limit, with the
//! search settings under study, optionally from a given start (e.g. a peer solver's optimum).
//! Node limits make every number but the seconds repeat on any machine.
//!
//! `cargo run --release --example solve_diag -- FILE SPEC N NODES [KEY=VALUE...]`
//!
//! Keys: `start=FILE` (lines `variable-name value`, as written by
//! `m.getVars()`/`v.VarName, v.X` in gurobipy; missing variables are 0), `progress=K` (the
//! incumbent and bound about every K nodes), and every key of `Settings::set` (`lns=0`,
//! `strong_iterations=I`, `top_depth=D`, …; `gap` defaults to 1e-4 here, the peer benchmark's;
//! `time=SECONDS` adds a wall-clock limit, and then seconds decide, so counts no longer repeat).
//! Prints the outcome and the node and time at which the gap first reached 1 %.

use std::collections::HashMap;

use mtlc::solve::{Settings, solve};

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [file, spec, n, nodes, options @ ..] = args.as_slice() else {
        return Err("usage: solve_diag FILE SPEC N NODES [KEY=VALUE...]".into());
    };
    let number = |what: &str, v: &str| v.parse::<f64>().map_err(|e| format!("{what}: {e}"));
    let emit_args = [file.as_str(), "--spec", spec, "-N", n];
    let mut err = Vec::new();
    let model = mtlc::cli::emitted_model(emit_args, &mut err)
        .map_err(|e| format!("{e:?}: {}", String::from_utf8_lossy(&err)))?
        .model;
    let mut settings = Settings {
        node_limit: number("NODES", nodes)? as u64,
        rel_gap: 1e-4,
        verbosity: 1,
        ..Settings::default()
    };
    let mut start = None;
    let mut progress = None;
    for option in options {
        let (key, value) = option
            .split_once('=')
            .ok_or_else(|| format!("`{option}` is not KEY=VALUE"))?;
        match key {
            "start" => {
                let text = std::fs::read_to_string(value).map_err(|e| format!("{value}: {e}"))?;
                let values: HashMap<&str, f64> = text
                    .lines()
                    .filter_map(|l| {
                        let (name, v) = l.split_once(' ')?;
                        Some((name, v.trim().parse().ok()?))
                    })
                    .collect();
                let x: Vec<f64> = model
                    .vars
                    .iter()
                    .map(|v| values.get(v.name.as_str()).copied().unwrap_or(0.0))
                    .collect();
                start = Some(x);
            }
            "progress" => progress = Some(number(key, value)? as u64),
            _ => settings.set(key, value)?,
        }
    }
    let o = solve(&model, &settings, start.as_deref());
    let one = o.reached_gap(0.01).map(|p| (p.nodes, p.seconds));
    println!(
        "{spec} N = {n}: {}; objective {:.2}, bound {:.2}, gap {:.2} %; {} nodes, {} strong-branching \
         solves, {:.1} LP iterations per node, {} heuristic solves, {} conflicts learnt, {} nodes \
         pruned by them; {} inaccurate and {} failed relaxations; {:.2} s",
        o.status,
        o.objective,
        o.bound,
        100.0 * o.gap,
        o.nodes,
        o.strong_solves,
        o.lp_iterations as f64 / o.nodes.max(1) as f64,
        o.heuristic_solves,
        o.conflicts,
        o.conflict_prunes,
        o.inaccurate_solves,
        o.failed_solves,
        o.time.as_secs_f64()
    );
    if let Some(every) = progress {
        let mut next = 0;
        for p in &o.progress {
            if p.nodes >= next {
                println!(
                    "node {}: objective {:.2}, bound {:.2}",
                    p.nodes, p.objective, p.bound
                );
                next = p.nodes + every;
            }
        }
    }
    match one {
        Some((nodes, seconds)) => println!("1 % gap at node {nodes} ({seconds:.2} s)"),
        None => println!("1 % gap not reached"),
    }
    Ok(())
}
