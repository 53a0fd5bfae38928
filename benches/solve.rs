//! Branch-and-bound on the relay-like model: nodes and times per branching rule.
//!
//! Run with `cargo bench --bench solve`; prints one table row per (model, branching rule).

use std::time::Duration;

use mtlc::solve::fixtures::{RelayLike, relay_like};
use mtlc::solve::{Branching, Settings, Status, solve};

fn secs(d: Option<Duration>) -> String {
    d.map_or_else(|| "-".to_string(), |d| format!("{:.3}", d.as_secs_f64()))
}

fn main() {
    let limit = Duration::from_secs(60);
    let cases = [
        ("N=8, 2 regions", RelayLike::default()),
        (
            "N=20, 2 regions",
            RelayLike {
                steps: 20,
                regions: 2,
                window: 8,
                ..RelayLike::default()
            },
        ),
    ];
    println!(
        "| model | bins | rule | status | nodes | first inc. (s) | 1 % gap (s) | nodes @1 % | optimal (s) | objective |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for (name, p) in &cases {
        let m = relay_like(p);
        for (rule, branching) in [
            ("most-fractional", Branching::MostFractional),
            ("pseudo-cost", Branching::PseudoCost),
        ] {
            let base = Settings {
                branching,
                time_limit: Some(limit),
                ..Settings::default()
            };
            let one = solve(
                &m,
                &Settings {
                    rel_gap: 1e-2,
                    ..base.clone()
                },
                None,
            );
            // "optimal" in this table is the 1e-4 gap the peers are compared at, set here
            // because the library's default is 1e-2 (`solve::DEFAULT_REL_GAP`).
            let full = solve(
                &m,
                &Settings {
                    rel_gap: 1e-4,
                    ..base
                },
                None,
            );
            let optimal = full.status == Status::Optimal;
            println!(
                "| {name} | {} | {rule} | {} | {} | {} | {} | {} | {} | {:.4} |",
                m.n_binaries(),
                full.status,
                full.nodes,
                secs(full.time_to_first_incumbent),
                secs(Some(one.time)),
                one.nodes,
                if optimal {
                    secs(Some(full.time))
                } else {
                    "-".into()
                },
                full.objective
            );
        }
    }
}
