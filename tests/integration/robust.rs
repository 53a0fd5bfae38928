//! The process around the pipeline: panics become exit 3 with a report, an unwritable output
//! is reported (exit 2), and nothing from the input reaches the terminal or JSON unescaped.

use std::io::Write;

use mtlc::cli::{Exit, guarded, run};

#[test]
fn a_panic_is_a_short_report_and_exit_3() {
    let mut err = Vec::new();
    let code = guarded(|| panic!("index {} out of range", 7), &mut err);
    assert_eq!(code, Exit::Internal);
    let text = String::from_utf8(err).unwrap();
    assert!(
        text.starts_with("error[E0000]: internal error (a bug in mtlc): index 7 out of range at tests/integration/robust.rs:"),
        "{text}"
    );
    assert!(text.contains("please report it"), "{text}");
    let mut err = Vec::new();
    assert_eq!(guarded(|| Exit::Infeasible, &mut err), Exit::Infeasible);
    assert!(err.is_empty());
}

/// A writer that fails like a closed pipe or a full disk.
struct Closed;

impl Write for Closed {
    fn write(&mut self, _: &[u8]) -> std::io::Result<usize> {
        Err(std::io::Error::other("no space left on device"))
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Err(std::io::Error::other("no space left on device"))
    }
}

#[test]
fn an_unwritable_output_is_reported_and_exits_2() {
    let mut err = Vec::new();
    let code = run(
        ["mtlc", "check", "specs/monitor.mtl"],
        &mut Closed,
        &mut err,
    );
    assert_eq!(code, Exit::Usage);
    let text = String::from_utf8(err).unwrap();
    assert_eq!(
        text,
        "error: cannot write the output: no space left on device\n"
    );
}

#[test]
fn the_binary_reports_a_full_disk() {
    let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else {
        return;
    };
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_mtlc"))
        .args(["check", "specs/monitor.mtl"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(full)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let text = String::from_utf8_lossy(&out.stderr);
    assert!(
        text.starts_with("error: cannot write the output: "),
        "{text}"
    );
}

const HOSTILE: &str = "signal x;\nspec s\u{1b}[2J = F (x > \u{202e}0);\n";

fn diagnose(format: &str) -> String {
    let path =
        std::env::temp_dir().join(format!("mtlc-hostile-{}-{format}.mtl", std::process::id()));
    std::fs::write(&path, HOSTILE).unwrap();
    let (mut out, mut err) = (Vec::new(), Vec::new());
    let p = path.display().to_string();
    let code = run(
        [
            "mtlc",
            "--color",
            "never",
            "--error-format",
            format,
            "check",
            p.as_str(),
        ],
        &mut out,
        &mut err,
    );
    std::fs::remove_file(path).unwrap();
    assert_eq!(code, Exit::Invalid);
    String::from_utf8(err).unwrap()
}

#[test]
fn terminal_escapes_in_the_input_are_not_echoed() {
    let human = diagnose("human");
    assert!(
        human.contains("spec s?[2J = F (x > ???0);"),
        "same-length placeholders: {human}"
    );
    for format in ["human", "plain"] {
        let text = diagnose(format);
        assert!(!text.contains('\u{1b}'), "{format}: {text:?}");
        assert!(!text.contains('\u{202e}'), "{format}: {text:?}");
        assert!(text.contains("E010"), "{format}: {text}");
    }
}

#[test]
fn json_diagnostics_stay_valid_json() {
    let text = diagnose("json");
    for line in text.lines() {
        let v: serde_json::Value =
            serde_json::from_str(line).unwrap_or_else(|e| panic!("{e}: {line:?}"));
        assert_eq!(v["severity"], "error");
        assert!(!line.contains('\u{1b}'));
    }
}
