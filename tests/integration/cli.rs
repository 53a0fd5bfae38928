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
