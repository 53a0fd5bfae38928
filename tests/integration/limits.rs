//! Formulas at the lowering budget (E0225) go through every entry point on a small stack: the
//! traversals are iterative and memoised over the DAG, so neither the nesting depth nor the
//! size of the `let` expansion reaches the machine stack or the running time.

use std::path::PathBuf;

/// A relay mission with a `let` chain nested `depth_lets` × 100 deep and a doubling `let` DAG
/// of `doublings` levels (4·2^doublings − 3 nodes as a tree).
fn mission(depth_lets: usize, doublings: usize) -> String {
    let mut s = String::from(
        "param Ts = 1;\nparam N = 3;\n\
         relay { states p, v; inputs u; outputs p; A = [0, 1; 0, 0]; B = [0; 1]; C = [1, 0];\n\
         x0 = [0, 0]; bounds u in [-1, 1]; bounds p, v in [-10, 10]; }\n\
         region home = box(lo [-1], hi [1]);\nlet d0 = relay in home;\n",
    );
    for i in 1..=depth_lets {
        s.push_str(&format!("let d{i} = {}d{};\n", "!".repeat(98), i - 1));
    }
    s.push_str("let s0 = relay.p > -5;\n");
    for i in 1..=doublings {
        s.push_str(&format!(
            "let s{i} = F[0, 1] s{} | G[0, 1] s{};\n",
            i - 1,
            i - 1
        ));
    }
    s.push_str(&format!(
        "spec deep = d{depth_lets};\nspec wide = s{doublings};\n"
    ));
    s
}

fn temp(name: &str, text: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("mtlc-limits-{}-{name}", std::process::id()));
    std::fs::write(&p, text).unwrap();
    p
}

/// Runs `mtlc args` on a thread with a 512 KiB stack: (exit code, stdout, stderr).
fn run_small_stack(args: Vec<String>) -> (u8, String, String) {
    std::thread::Builder::new()
        .stack_size(512 * 1024)
        .spawn(move || {
            let (mut out, mut err) = (Vec::new(), Vec::new());
            let code = mtlc::cli::run(
                std::iter::once("mtlc".to_string()).chain(args),
                &mut out,
                &mut err,
            );
            (
                code.code(),
                String::from_utf8_lossy(&out).into_owned(),
                String::from_utf8_lossy(&err).into_owned(),
            )
        })
        .unwrap()
        .join()
        .unwrap()
}

#[test]
fn every_entry_point_handles_formulas_at_the_budget() {
    let depth = mtlc::lower::MAX_FORMULA_DEPTH as usize / 100;
    let file = temp("budget.mtl", &mission(depth, 17));
    let trace = temp(
        "budget.csv",
        "time,relay.p,relay.u.u\n0,0,0\n1,0,0\n2,0,1\n3,0.5,0\n4,1,0\n",
    );
    let (f, t) = (file.display().to_string(), trace.display().to_string());
    let runs: Vec<Vec<&str>> = vec![
        vec!["check", &f],
        vec!["check", &f, "--trace", &t],
        vec!["check", &f, "--trace", &t, "--format", "json"],
        vec!["debug", "ir", &f],
        vec!["debug", "progress", &f, "--trace", &t, "--at", "2"],
        vec!["emit", &f, "--spec", "deep", "--format", "lp"],
        vec!["emit", &f, "--spec", "wide", "--format", "lp"],
        vec![
            "emit", &f, "--spec", "wide", "--at", "2", "--trace", &t, "--format", "mps",
        ],
        vec!["synth", &f, "--spec", "deep", "--time-limit", "10"],
        vec!["synth", &f, "--spec", "wide", "--time-limit", "10"],
    ];
    for args in runs {
        let (code, out, err) = run_small_stack(args.iter().map(|a| a.to_string()).collect());
        assert!(
            code == 0 || code == 4,
            "mtlc {}: exit {code}\n{err}",
            args.join(" ")
        );
        assert!(
            out.len() < 2_000_000,
            "mtlc {}: {} bytes of output (the DAG is printed, not its tree)",
            args.join(" "),
            out.len()
        );
    }
    let (_, ir, _) = run_small_stack(vec!["debug".into(), "ir".into(), f.clone()]);
    assert!(ir.contains("spec wide = "), "{ir}");
    assert!(
        ir.contains("let _f"),
        "shared subformulas are printed once: {ir}"
    );
    std::fs::remove_file(file).unwrap();
    std::fs::remove_file(trace).unwrap();
}

#[test]
fn one_more_level_is_e0225() {
    let depth = mtlc::lower::MAX_FORMULA_DEPTH as usize / 98 + 1;
    for src in [mission(depth, 1), mission(1, 19)] {
        let d = mtlc::cli::front(&src).unwrap_err();
        assert_eq!(d.iter().next().unwrap().code.as_str(), "E0225");
    }
}

/// The printed form of every shipped spec reads back to a formula that prints the same.
#[test]
fn specs_round_trip_through_the_printer() {
    for path in [
        "specs/paper.mtl",
        "specs/patrol.mtl",
        "specs/reach_avoid.mtl",
        "specs/monitor.mtl",
        "tests/fixtures/ok/operators.mtl",
        "tests/fixtures/ok/explorers_unicycle.mtl",
    ] {
        let src =
            std::fs::read_to_string(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path)).unwrap();
        let m = mtlc::cli::front(&src).unwrap().mission;
        let mut again = src.clone();
        for s in &m.specs {
            let text = mtlc::ir::print::formula(&m, s.root);
            again.push_str(&format!("\nspec {}__again = {text};\n", s.name.value));
        }
        let m2 = mtlc::cli::front(&again).unwrap().mission;
        for s in &m.specs {
            let back = m2.spec(&format!("{}__again", s.name.value)).unwrap();
            assert_eq!(
                mtlc::ir::print::formula(&m2, back.root),
                mtlc::ir::print::formula(&m, s.root),
                "{path}: spec {}",
                s.name.value
            );
        }
    }
}

/// Issue 12, item 2: user numbers that would size an allocation or a loop are checked, and
/// intervals longer than the trace or horizon cost nothing.
#[test]
fn resource_limits() {
    let relay = "tests/fixtures/robust/relay.mtl";
    let trace = "tests/fixtures/robust/trace.csv";
    let cases: &[(&str, &[&str])] = &[
        (
            "huge_params",
            &["check", "tests/fixtures/robust/huge_params.mtl"],
        ),
        (
            "horizon_flag",
            &["emit", relay, "--spec", "huge_until", "-N", "1000000000"],
        ),
        (
            "facets",
            &[
                "emit",
                relay,
                "--spec",
                "huge_until",
                "--distance",
                "polyhedral:4294967295",
            ],
        ),
        (
            "time_limit",
            &[
                "synth",
                relay,
                "--spec",
                "huge_until",
                "--time-limit",
                "1e20",
            ],
        ),
        (
            "steps",
            &["synth", relay, "--simulate", "--steps", "4000000000"],
        ),
        (
            "model_size",
            &["emit", relay, "--spec", "wide", "-N", "10000"],
        ),
        (
            "progress_windows",
            &["debug", "progress", relay, "--trace", trace, "--at", "1"],
        ),
        (
            "until_lower_end",
            &["synth", relay, "--spec", "huge_until", "--time-limit", "10"],
        ),
    ];
    for (name, args) in cases {
        insta::assert_snapshot!(format!("resource_limits_{name}"), crate::transcript(args));
    }
}
