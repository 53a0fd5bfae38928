//! The CLI run in-process: stdout, stderr and exit code of typical invocations.

use mtlc::cli::{Exit, run};

fn mtlc(args: &[&str]) -> String {
    let (mut out, mut err) = (Vec::new(), Vec::new());
    let mut full = vec!["mtlc", "--color", "never"];
    full.extend_from_slice(args);
    let code = run(full, &mut out, &mut err);
    format!(
        "exit: {} ({code:?})\n--- stdout\n{}--- stderr\n{}",
        code.code(),
        String::from_utf8_lossy(&out),
        String::from_utf8_lossy(&err)
    )
}

#[test]
fn check_ok() {
    insta::assert_snapshot!(mtlc(&["check", "specs/paper.mtl", "--spec", "s2_phi3"]));
}

#[test]
fn check_ok_json() {
    insta::assert_snapshot!(mtlc(&["check", "specs/monitor.mtl", "--format", "json"]));
}

#[test]
fn check_bad() {
    insta::assert_snapshot!(mtlc(&["check", "tests/fixtures/err/accumulated.mtl"]));
}

#[test]
fn check_bad_json_errors() {
    insta::assert_snapshot!(mtlc(&[
        "--error-format",
        "json",
        "check",
        "tests/fixtures/err/wrong_kind.mtl"
    ]));
}

#[test]
fn check_bad_plain_errors() {
    insta::assert_snapshot!(mtlc(&[
        "--error-format",
        "plain",
        "check",
        "tests/fixtures/err/unknown_param.mtl"
    ]));
}

#[test]
fn check_unknown_spec() {
    insta::assert_snapshot!(mtlc(&["check", "specs/paper.mtl", "--spec", "s1_phi4"]));
}

#[test]
fn usage_errors_exit_2() {
    let (mut out, mut err) = (Vec::new(), Vec::new());
    assert_eq!(run(["mtlc", "check"], &mut out, &mut err), Exit::Usage);
    assert_eq!(run(["mtlc", "frobnicate"], &mut out, &mut err), Exit::Usage);
    assert_eq!(
        run(["mtlc", "check", "no/such/file.mtl"], &mut out, &mut err),
        Exit::Usage
    );
    assert_eq!(Exit::Usage.code(), 2);
}

#[test]
fn debug_ir_matches_the_printer() {
    let (mut out, mut err) = (Vec::new(), Vec::new());
    let code = run(
        ["mtlc", "debug", "ir", "specs/reach_avoid.mtl"],
        &mut out,
        &mut err,
    );
    assert_eq!(code, Exit::Valid);
    let src = std::fs::read_to_string("specs/reach_avoid.mtl").unwrap();
    let m = mtlc::cli::front(&src).unwrap().mission;
    assert_eq!(
        String::from_utf8(out).unwrap(),
        mtlc::ir::print::mission(&m)
    );
}

#[test]
fn debug_parse_prints_the_tree() {
    let (mut out, mut err) = (Vec::new(), Vec::new());
    let code = run(
        ["mtlc", "debug", "parse", "specs/monitor.mtl"],
        &mut out,
        &mut err,
    );
    assert_eq!(code, Exit::Valid);
    let text = String::from_utf8(out).unwrap();
    assert!(text.contains("Signal {"), "{text}");
    assert!(text.contains("Until {"), "{text}");
}

#[test]
fn check_renders_warnings() {
    insta::assert_snapshot!(mtlc(&["check", "tests/fixtures/ok/inexact_seconds.mtl"]));
}

#[test]
fn check_not_utf8() {
    let dir = std::env::temp_dir().join(format!("mtlc-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("latin1.mtl");
    std::fs::write(&file, b"signal x;\nspec caf\xe9 = G (x > 0);\n").unwrap();
    let (mut out, mut err) = (Vec::new(), Vec::new());
    let code = run(
        [
            "mtlc",
            "--color",
            "never",
            "--error-format",
            "json",
            "check",
            file.to_str().unwrap(),
        ],
        &mut out,
        &mut err,
    );
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(code, Exit::Invalid);
    let err = String::from_utf8(err).unwrap();
    assert!(err.contains("mtlc::E0109"), "{err}");
    assert!(err.contains("\"offset\": 18"), "{err}");
}

/// `check --trace --signal`: the CSV of a small trace (the spec, its `let` and its second
/// conjunct at every sample), the same bytes on a second run, no temporary file left behind, and
/// E0512 (exit 1) for a file in a missing directory, which leaves the target untouched.
#[test]
fn check_writes_the_signal_csv() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("signal-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("sig.csv");
    let out_s = out.to_str().unwrap();
    let args = [
        "check",
        "tests/fixtures/signal/reach_avoid.mtl",
        "--trace",
        "tests/fixtures/signal/reach_avoid.csv",
        "--signal",
        out_s,
        "--signal-of",
        "near",
        "--signal-of",
        "2",
    ];
    let t = crate::transcript(&args).replace(dir.to_str().unwrap(), "<tmp>");
    let csv = std::fs::read_to_string(&out).unwrap();
    crate::transcript(&args);
    assert_eq!(std::fs::read_to_string(&out).unwrap(), csv, "deterministic");
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(Result::ok)
        .map(|e| e.file_name())
        .collect();
    assert_eq!(left, ["sig.csv"], "no temporary file left");
    let bad = dir.join("missing").join("sig.csv");
    let mut bad_args = args;
    bad_args[5] = bad.to_str().unwrap();
    let failed = crate::transcript(&bad_args);
    assert!(
        failed.contains("exit: 1") && failed.contains("E0512"),
        "{failed}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
    insta::assert_snapshot!(format!("{t}--- sig.csv\n{csv}"));
}

#[test]
fn signal_needs_a_trace_and_signal_of_needs_signal() {
    for args in [
        &[
            "check",
            "tests/fixtures/signal/reach_avoid.mtl",
            "--signal",
            "x.csv",
        ][..],
        &[
            "check",
            "tests/fixtures/signal/reach_avoid.mtl",
            "--trace",
            "tests/fixtures/signal/reach_avoid.csv",
            "--signal-of",
            "near",
        ],
    ] {
        let t = crate::transcript(args);
        assert!(t.contains("exit: 2"), "{t}");
        assert!(t.contains("required"), "{t}");
    }
}
