//! Encoding time of the paper-like mission for N ∈ {20, 200, 400} and 3 or 30 explorers.
//!
//! Run with `cargo bench --bench encode`; prints one table row per case: the median wall time
//! over repetitions, the model's size, and the time and rows per N·|φ| (|φ| = formula nodes),
//! which stay roughly constant when the encoding grows linearly.

#[path = "../tests/encode/missions.rs"]
#[allow(
    dead_code,
    reason = "shared with the encode test binary, which uses all of it"
)]
mod missions;

use std::time::Instant;

use mtlc::ir::SpecId;
use mtlc::milp::encode::{DistanceEncoding, EncodeInput, EncodeOptions, Encoding, encode};

fn main() {
    println!(
        "{:>4} {:>4} {:>5} {:>9} {:>10} {:>7} {:>6} {:>7} {:>6} {:>9} {:>10} {:>9}",
        "N",
        "Q",
        "enc",
        "|phi|",
        "median_us",
        "vars",
        "bins",
        "rows",
        "cones",
        "nonzeros",
        "ns/(N|phi|)",
        "rows/(N|phi|)"
    );
    for (n, q) in [(20, 3), (200, 3), (400, 3), (20, 30), (200, 30), (400, 30)] {
        for (tag, opts) in [
            ("cone", EncodeOptions::default()),
            (
                "poly8",
                EncodeOptions {
                    distance: DistanceEncoding::Polyhedral(8),
                    ..EncodeOptions::default()
                },
            ),
            (
                "cmpct",
                EncodeOptions {
                    encoding: Encoding::Compact,
                    ..EncodeOptions::default()
                },
            ),
        ] {
            run(n, q, tag, &opts);
        }
    }
}

fn run(n: usize, q: usize, tag: &str, opts: &EncodeOptions) {
    let (m, ad, bd, est) = missions::paper(q, n, 20);
    let hist = missions::paper_history(&m);
    let Some(x0) = m.relay.as_ref().map(|r| r.x0.clone()) else {
        return;
    };
    let input = EncodeInput {
        mission: &m,
        spec: SpecId(0),
        a_d: &ad,
        b_d: &bd,
        step: 0,
        horizon: Some(n as u32),
        x0: &x0,
        history: &hist,
        history_rho: &[],
        history_scale: &[],
        estimates: &est,
    };
    let reps = if n * q > 1000 { 5 } else { 50 };
    let mut times = Vec::with_capacity(reps);
    let mut last = None;
    for _ in 0..reps {
        let t = Instant::now();
        let e = encode(&input, opts);
        times.push(t.elapsed().as_secs_f64());
        last = Some(e);
    }
    times.sort_by(f64::total_cmp);
    let med = times[times.len() / 2];
    let e = match last {
        Some(Ok(e)) => e,
        Some(Err(d)) => {
            let msg: Vec<String> = d
                .iter()
                .map(|d| format!("{}: {}", d.code, d.message))
                .collect();
            println!("{n:>4} {q:>4} {tag:>5} failed: {}", msg.join("; "));
            return;
        }
        None => return,
    };
    let size = m.formulas.nodes().len();
    let per = (n * size) as f64;
    let s = &e.stats;
    println!(
        "{:>4} {:>4} {:>5} {:>9} {:>10.1} {:>7} {:>6} {:>7} {:>6} {:>9} {:>10.1} {:>9.2}",
        n,
        q,
        tag,
        size,
        med * 1e6,
        s.vars,
        s.binaries,
        s.rows,
        s.cones,
        s.nonzeros,
        med * 1e9 / per,
        s.rows as f64 / per
    );
}
