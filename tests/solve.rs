//! Branch-and-bound against brute-force enumeration and per-class cases.

use mtlc::solve::fixtures::{RelayLike, relay_like};
use mtlc::solve::{Settings, solve};

#[test]
fn relay_like_smoke() {
    for steps in [4, 8, 12] {
        for presolve in [true, false] {
            let m = relay_like(&RelayLike {
                steps,
                ..RelayLike::default()
            });
            let s = Settings {
                presolve,
                ..Settings::default()
            };
            let out = solve(&m, &s, None);
            eprintln!(
                "{} bin {} rows {} -> {out}\n{:?}",
                m.n_binaries(),
                m.rows.len(),
                m.vars.len(),
                out.presolve
            );
        }
    }
}
