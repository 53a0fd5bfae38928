//! A structured generator of adversarial missions and traces — `let` chains, shared `let` DAGs
//! (`let f{i} = f{i-1} & f{i-1}`), huge and inverted intervals, extreme numbers — and a bounded
//! property over it: every entry point of [`super::entry_points`] (`check`, `check --trace`,
//! `emit`, `synth` at a small node limit, `debug progress`) keeps its contract (no panic, no
//! internal error, invalid input explained by a coded diagnostic) and returns within
//! [`BOUND`]. The fuzz targets of `fuzz/` run the same entry points on raw bytes.

use std::fmt::Write as _;
use std::time::{Duration, Instant};

use proptest::prelude::*;

use super::entry_points;

/// The longest an entry point may take on one generated case (debug build, loaded machine):
/// far above what any case needs, far below a hang.
const BOUND: Duration = Duration::from_secs(60);

/// A relay (a double integrator, output `p`, input `u`) and a region; the generated `let`s
/// and specs follow.
const HEADER: &str = "param Ts = 1;\nparam N = 3;\n\
    relay { states p, v; inputs u; outputs p; A = [0, 1; 0, 0]; B = [0; 1]; C = [1, 0];\n\
    x0 = [0, 0]; bounds u in [-1, 1]; bounds p, v in [-10, 10]; }\n\
    region home = box(lo [-1], hi [1]);\n";

/// Numbers as written in a mission or a trace: ordinary ones and the extremes.
fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        (-20i32..20).prop_map(|k| k.to_string()),
        (-1e3f64..1e3).prop_map(|x| format!("{x}")),
        Just("0".to_string()),
        Just("1e308".to_string()),
        Just("-1e308".to_string()),
        Just("1.7976931348623157e308".to_string()),
        Just("1e400".to_string()),
        Just("5e-324".to_string()),
        Just("4294967295".to_string()),
        Just("18446744073709551616".to_string()),
        Just("1e20".to_string()),
    ]
}

/// Interval ends: small, huge, beyond `u32`, fractional.
fn end() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => (0u32..6).prop_map(|k| k.to_string()),
        1 => Just("4294967295".to_string()),
        1 => Just("4000000000".to_string()),
        1 => Just("100000000".to_string()),
        1 => Just("1e8".to_string()),
        1 => Just("99999999999999999999".to_string()),
        1 => Just("2.5".to_string()),
    ]
}

fn interval() -> impl Strategy<Value = String> {
    (end(), end()).prop_map(|(a, b)| format!("[{a}, {b}]"))
}

/// A formula over `relay.p`, `home` and the names `c_top` (the chain) and `f_top` (the DAG).
fn formula() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        number().prop_map(|x| format!("relay.p > {x}")),
        number().prop_map(|x| format!("relay.p <= {x}")),
        Just("relay in home".to_string()),
        Just("c_top".to_string()),
        Just("f_top".to_string()),
        Just("true".to_string()),
    ];
    leaf.prop_recursive(4, 24, 3, |inner| {
        prop_oneof![
            inner.clone().prop_map(|f| format!("!({f})")),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("({a}) & ({b})")),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("({a}) | ({b})")),
            (interval(), inner.clone()).prop_map(|(i, f)| format!("F{i} ({f})")),
            (interval(), inner.clone()).prop_map(|(i, f)| format!("G{i} ({f})")),
            (interval(), inner.clone(), inner).prop_map(|(i, a, b)| format!("({a}) U{i} ({b})")),
        ]
    })
}

/// A mission: the header, a `let` chain of `chain` negations, a doubling DAG of `doublings`
/// levels, and one spec.
fn mission(chain: usize, doublings: usize, spec: &str) -> String {
    let mut s = String::from(HEADER);
    s.push_str("let c0 = relay.p > 0;\n");
    for i in 1..=chain {
        let _ = writeln!(s, "let c{i} = !c{};", i - 1);
    }
    let _ = writeln!(s, "let c_top = c{chain};");
    s.push_str("let f0 = relay in home;\n");
    for i in 1..=doublings {
        let _ = writeln!(s, "let f{i} = f{} & f{};", i - 1, i - 1);
    }
    let _ = writeln!(s, "let f_top = f{doublings};");
    let _ = writeln!(s, "spec s = {spec};");
    s
}

/// A trace of the header's signals, with `rows` rows of the given values.
fn trace(values: &[String], rows: usize) -> String {
    let mut s = String::from("time,relay.p,relay.u.u\n");
    for r in 0..rows {
        let v = |k: usize| {
            values
                .get((r + k) % values.len().max(1))
                .map_or("0", String::as_str)
        };
        let _ = writeln!(s, "{r},{},{}", v(0), v(1));
    }
    s
}

/// Runs `entry` on `data` and checks that it returns within [`BOUND`].
fn bounded(name: &str, entry: fn(&[u8]) -> u8, data: &[u8]) {
    let started = Instant::now();
    entry(data);
    let took = started.elapsed();
    assert!(took < BOUND, "{name} took {took:?}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(20))]

    #[test]
    fn generated_missions_keep_every_entry_points_contract(
        chain in prop_oneof![0usize..4, 500usize..3000],
        doublings in prop_oneof![0usize..4, 16usize..40],
        spec in formula(),
        values in proptest::collection::vec(number(), 1..6),
        rows in 0usize..8,
    ) {
        let m = mission(chain, doublings, &spec);
        let mut with_trace = m.clone().into_bytes();
        with_trace.push(0);
        with_trace.extend_from_slice(trace(&values, rows).as_bytes());
        bounded("check", entry_points::check, m.as_bytes());
        bounded("check --trace", entry_points::check_trace, &with_trace);
        bounded("emit", entry_points::emit, m.as_bytes());
        bounded("synth", entry_points::synth, m.as_bytes());
        bounded("debug progress", entry_points::progress, &with_trace);
    }
}

/// The generator's missions are valid at small sizes (so the property above exercises every
/// stage, not only the error paths): a short chain and DAG, a huge interval, extreme numbers.
#[test]
fn small_generated_missions_pass_every_entry_point() {
    let m = mission(
        2,
        3,
        "(F[0, 4294967295] (c_top)) | (G[1, 3] (f_top & relay.p > 1e308))",
    );
    let values = ["1e308", "-1e308", "5e-324"].map(String::from);
    let mut with_trace = m.clone().into_bytes();
    with_trace.push(0);
    with_trace.extend_from_slice(trace(&values, 4).as_bytes());
    assert_eq!(entry_points::check(m.as_bytes()), 0);
    assert_eq!(entry_points::check_trace(&with_trace), 0);
    assert_eq!(entry_points::emit(m.as_bytes()), 0);
    assert_eq!(entry_points::synth(m.as_bytes()), 0);
    assert_eq!(entry_points::progress(&with_trace), 0);
}
