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
        human.contains(r"spec s\u{1b}[2J = F (x > \u{202e}0);"),
        "visible escapes: {human}"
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

/// Issue 12, items 8 and 9: a trace at another rate than `Ts` is an error, and L(φ) is exact.
#[test]
fn wrong_answers_are_caught() {
    let cases: &[(&str, &[&str])] = &[
        (
            "trace_rate",
            &[
                "check",
                "tests/fixtures/robust/half_second.mtl",
                "--trace",
                "tests/fixtures/robust/trace_1hz.csv",
            ],
        ),
        (
            "long_formula",
            &["check", "tests/fixtures/robust/long_formula.mtl"],
        ),
    ];
    for (name, args) in cases {
        insta::assert_snapshot!(format!("wrong_answers_{name}"), crate::transcript(args));
    }
}

/// Issue 12, item 7: with Ts = 1e-7 the written plan's `time` column still increases and the
/// plan re-checks to the verdict `synth` reported.
#[test]
fn written_plans_round_trip_at_tiny_sampling_periods() {
    let dir = std::env::temp_dir().join(format!("mtlc-robust-tiny-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let d = dir.display().to_string();
    let mission = "tests/fixtures/robust/tiny_ts.mtl";
    let (mut out, mut err) = (Vec::new(), Vec::new());
    let code = run(
        ["mtlc", "synth", mission, "--out", d.as_str()],
        &mut out,
        &mut err,
    );
    let out = String::from_utf8(out).unwrap();
    assert_eq!(code, Exit::Valid, "{out}{}", String::from_utf8_lossy(&err));
    let planned = out
        .lines()
        .find(|l| l.starts_with("plan check: "))
        .unwrap()
        .trim_start_matches("plan check: ")
        .split(' ')
        .next()
        .unwrap()
        .to_string();
    let csv = std::fs::read_to_string(dir.join("plan.csv")).unwrap();
    let times: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(times.windows(2).all(|w| w[1] > w[0]), "{csv}");
    let plan = dir.join("plan.csv").display().to_string();
    let (mut out, mut err) = (Vec::new(), Vec::new());
    let code = run(
        [
            "mtlc",
            "check",
            mission,
            "--trace",
            plan.as_str(),
            "--format",
            "json",
        ],
        &mut out,
        &mut err,
    );
    assert_eq!(code, Exit::Valid, "{}", String::from_utf8_lossy(&err));
    let checked: serde_json::Value = serde_json::from_slice(&out).unwrap();
    assert_eq!(
        checked["trace"]["specs"][0]["verdict"],
        planned.as_str(),
        "{checked}"
    );
    std::fs::remove_dir_all(dir).unwrap();
}

/// `mtlc synth MISSION --out DIR` in-process: the exit status and standard error.
fn synth_out(mission: &str, dir: &std::path::Path) -> (Exit, String) {
    let d = dir.display().to_string();
    let (mut out, mut err) = (Vec::new(), Vec::new());
    let code = run(
        [
            "mtlc",
            "--color",
            "never",
            "synth",
            mission,
            "--out",
            d.as_str(),
        ],
        &mut out,
        &mut err,
    );
    (code, String::from_utf8_lossy(&err).into_owned())
}

/// Issue 12, item 11: `--out DIR` is replaced as a whole (staged beside it, renamed into
/// place), never written through a link, and a directory mtlc did not write is refused.
#[test]
fn out_directories_are_replaced_whole() {
    let base = std::env::temp_dir().join(format!("mtlc-robust-out-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    std::fs::create_dir_all(&base).unwrap();
    let mission = "tests/fixtures/robust/tiny_ts.mtl";
    let dir = base.join("run");
    // A folder with someone else's files is refused and left alone.
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    let (code, err) = synth_out(mission, &dir);
    assert_eq!(code, Exit::Usage, "{err}");
    assert!(
        err.contains("E0675") && err.contains("did not write"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("notes.txt")).unwrap(),
        "mine"
    );
    std::fs::remove_dir_all(&dir).unwrap();
    // A first run, then a file of that run's folder left over: the next run replaces it all.
    let (code, err) = synth_out(mission, &dir);
    assert_eq!(code, Exit::Valid, "{err}");
    std::fs::write(dir.join("stale.csv"), "from an earlier run").unwrap();
    let (code, err) = synth_out(mission, &dir);
    assert_eq!(code, Exit::Valid, "{err}");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, [".mtlc-out", "plan.csv"]);
    let leftovers: Vec<_> = std::fs::read_dir(&base)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".mtlc-"))
        .collect();
    assert!(leftovers.is_empty(), "staging left behind: {leftovers:?}");
    // A link at `--out` is replaced by a directory; what it pointed to is not touched.
    #[cfg(unix)]
    {
        let target = base.join("elsewhere");
        std::fs::create_dir_all(&target).unwrap();
        std::fs::write(target.join(".mtlc-out"), "").unwrap();
        std::fs::write(target.join("plan.csv"), "kept").unwrap();
        let link = base.join("link");
        std::os::unix::fs::symlink(&target, &link).unwrap();
        let (code, err) = synth_out(mission, &link);
        assert_eq!(code, Exit::Valid, "{err}");
        assert!(
            !std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert!(
            std::fs::read_to_string(link.join("plan.csv"))
                .unwrap()
                .starts_with("time,")
        );
        assert_eq!(
            std::fs::read_to_string(target.join("plan.csv")).unwrap(),
            "kept"
        );
    }
    std::fs::remove_dir_all(&base).unwrap();
}

/// A synth transcript without what the search's path decides (node count, which of several
/// equally good inputs, on which side of a zero-width region's boundary round-off lands the
/// plan): the snapshots are of the messages; the tests assert the verdicts.
fn solved(text: &str) -> String {
    text.lines()
        .filter(|l| {
            let input_row = l.trim_start().split_once(": [").is_some_and(|(k, _)| {
                l.starts_with("    ") && k.chars().all(|c| c.is_ascii_digit())
            });
            !l.starts_with("nodes: ")
                && !l.starts_with("inputs [")
                && !l.starts_with("plan check: ")
                && !input_row
        })
        .map(|l| format!("{l}\n"))
        .collect()
}

/// Issue 12, item 6: a point goal, a zero-width slab, a radius-0 ball and regions 1e-7 wide are
/// feasible, and the planning margin (capped at a quarter of a region's extent) keeps them so;
/// a region without interior gets W0226.
#[test]
fn small_and_degenerate_regions_stay_feasible() {
    insta::assert_snapshot!(
        "degenerate_region_warning",
        crate::transcript(&["check", "tests/fixtures/robust/point_goal.mtl"])
    );
    let cases: &[(&str, &str)] = &[
        ("point_goal", "reach"),
        ("point_goal", "slab"),
        ("ball_radius0", "reach"),
        ("micro_regions", "reach"),
        ("micro_regions", "corner"),
    ];
    for (file, spec) in cases {
        let path = format!("tests/fixtures/robust/{file}.mtl");
        let text = crate::transcript(&["synth", path.as_str(), "--spec", spec]);
        assert!(text.contains("\nexit: 0\n"), "{text}");
        assert!(
            text.contains("weakly satisfied within 1e-6 relative: yes"),
            "{text}"
        );
        insta::assert_snapshot!(format!("small_regions_{file}_{spec}"), solved(&text));
    }
}

/// A writer whose reader has gone, as standard output under `| head -c1`.
struct Gone;

impl Write for Gone {
    fn write(&mut self, _: &[u8]) -> std::io::Result<usize> {
        Err(std::io::ErrorKind::BrokenPipe.into())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Err(std::io::ErrorKind::BrokenPipe.into())
    }
}

/// Issue 12, item 12: a closed standard output ends mtlc quietly with 141 (as SIGPIPE ends
/// other tools), in-process and for the binary.
#[test]
fn a_closed_pipe_exits_quietly() {
    let mut err = Vec::new();
    let code = run(["mtlc", "check", "specs/monitor.mtl"], &mut Gone, &mut err);
    assert_eq!(code, Exit::BrokenPipe);
    assert_eq!(code.code(), 141);
    assert!(err.is_empty(), "{}", String::from_utf8_lossy(&err));
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_mtlc"))
        .args(["emit", "specs/paper.mtl", "-q", "-N", "20"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(141));
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Every control character U+0000–U+001F and DEL, in a mission and in a trace, gives JSON
/// diagnostics that `serde_json` parses, with no raw control character in them.
#[test]
fn json_diagnostics_escape_every_control_character() {
    let controls: Vec<char> = (0u8..0x20).chain([0x7f]).map(char::from).collect();
    let mut mission = String::from("param Ts = 1;\nsignal x;\n");
    let mut csv = String::from("time,x\n");
    for (i, c) in controls.iter().enumerate() {
        mission.push_str(&format!("spec s{i} = F (x > {c}0{c});\n"));
        if !matches!(c, '\n' | '\r') {
            csv.push_str(&format!("{i},{c}1{c}\n"));
        }
    }
    let dir = std::env::temp_dir().join(format!("mtlc-controls-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let m = dir.join("m\u{1}\u{7f}.mtl");
    std::fs::write(&m, &mission).unwrap();
    let t = dir.join("t.csv");
    std::fs::write(&t, &csv).unwrap();
    std::fs::write(
        dir.join("ok.mtl"),
        "param Ts = 1;\nsignal x;\nspec s = F (x > 0);\n",
    )
    .unwrap();
    let runs = [
        vec!["check".to_string(), m.display().to_string()],
        vec![
            "check".to_string(),
            dir.join("ok.mtl").display().to_string(),
            "--trace".to_string(),
            t.display().to_string(),
        ],
    ];
    for args in runs {
        let (mut out, mut err) = (Vec::new(), Vec::new());
        let argv = ["mtlc", "--error-format", "json"]
            .into_iter()
            .map(String::from)
            .chain(args);
        let code = run(argv, &mut out, &mut err);
        assert_eq!(code, Exit::Invalid);
        let text = String::from_utf8(err).unwrap();
        assert!(!text.is_empty());
        for line in text.lines() {
            let v: serde_json::Value =
                serde_json::from_str(line).unwrap_or_else(|e| panic!("{e}: {line:?}"));
            assert!(v["code"].as_str().unwrap().starts_with("mtlc::E0"), "{v}");
            assert!(
                !line.chars().any(|c| c.is_control()),
                "a raw control character: {line:?}"
            );
        }
    }
    std::fs::remove_dir_all(dir).unwrap();
}

/// Issue 12, item 12: the messages of a mission and a trace holding terminal escape codes, as
/// a user sees them (snapshots), and as JSON.
#[test]
fn escape_codes_are_shown_not_sent() {
    for (name, args) in [
        (
            "mission",
            &["check", "tests/fixtures/robust/escape_codes.mtl"][..],
        ),
        (
            "trace",
            &[
                "check",
                "tests/fixtures/robust/escape_trace.mtl",
                "--trace",
                "tests/fixtures/robust/escape_codes.csv",
            ][..],
        ),
        (
            "json",
            &[
                "--error-format",
                "json",
                "check",
                "tests/fixtures/robust/escape_codes.mtl",
            ][..],
        ),
    ] {
        let text = crate::transcript(args);
        assert!(
            !text.contains('\u{1b}') && !text.contains('\u{7}'),
            "{text:?}"
        );
        insta::assert_snapshot!(format!("escape_codes_{name}"), text);
    }
}

/// Issue 12, item 5: big-M values beyond 1e7 · (1 + |b|) are refused with E0410 (input bounds
/// of 1e50, large B and C entries); a plan that fails its re-check is E0681 (exit 5); state
/// bounds of 1e6 are planned and re-check.
#[test]
fn badly_scaled_models_are_refused_with_a_hint() {
    for file in ["huge_input_bounds", "large_bc"] {
        let path = format!("tests/fixtures/robust/{file}.mtl");
        for cmd in ["synth", "emit"] {
            let text = crate::transcript(&[cmd, path.as_str()]);
            assert!(
                text.contains("\nexit: 1\n") && text.contains("E0410"),
                "{text}"
            );
            if cmd == "synth" {
                insta::assert_snapshot!(format!("badly_scaled_{file}"), text);
            }
        }
    }
    // Within the limit, the solver's plan either re-checks (exit 0) or is numerical trouble
    // (E0681, exit 5), never a bug; which one depends on the solver, so the E0681 path itself
    // is tested on a constructed plan (`a_plan_that_misses_fails_its_recheck_with_e0681`).
    let text = crate::transcript(&["synth", "tests/fixtures/robust/scaled_miss.mtl"]);
    let rechecked = text.contains("\nexit: 0\n") && text.contains("relative: yes");
    let trouble = text.contains("\nexit: 5\n") && text.contains("E0681");
    assert!(rechecked || trouble, "{text}");
    assert!(!text.contains("a bug in mtlc"), "{text}");
    let text = crate::transcript(&["synth", "tests/fixtures/robust/bounds_1e6.mtl"]);
    assert!(text.contains("\nexit: 0\n"), "{text}");
    assert!(
        text.contains("weakly satisfied within 1e-6 relative: yes"),
        "{text}"
    );
}

/// `path`'s mission and its first spec, analysed.
fn first_spec(path: &str) -> (String, mtlc::analysis::Analysed, mtlc::ir::SpecId) {
    let text = std::fs::read_to_string(path).expect("fixture");
    let analysed = mtlc::compile(&text).expect("the fixture compiles");
    (text, analysed, mtlc::ir::SpecId::from_index(0))
}

/// The model point whose relay inputs are `u` (one input per step) and every other variable 0:
/// the re-check reads only the inputs, simulating the outputs from them.
fn plan_point(
    analysed: &mtlc::analysis::Analysed,
    spec: mtlc::ir::SpecId,
    opts: &mtlc::synth::SynthOptions,
    u: &[f64],
) -> Vec<f64> {
    let enc = mtlc::synth::encode_initial(analysed, spec, opts).expect("encodes");
    let mut x = vec![0.0; enc.model.vars.len()];
    for (row, value) in enc.u.iter().zip(u) {
        x[row[0].index()] = *value;
    }
    x
}

/// Issue 12, item 5: the re-check's tolerance is relative to the data's scale. At outputs of
/// 1e6 a plan 1e-3 short of the goal's face (beyond the absolute 1e-6, within 1e-6 of the
/// numbers compared) passes; the zero plan, 1e6 short, fails; and the same 1e-3 miss at a
/// scale of 1 fails.
#[test]
fn the_recheck_tolerance_is_relative_to_the_data_scale() {
    use mtlc::synth::{SynthOptions, recheck_initial};
    let (_, analysed, spec) = first_spec("tests/fixtures/robust/large_scale_plan.mtl");
    let opts = SynthOptions::default();
    let check = |u: &[f64]| {
        let x = plan_point(&analysed, spec, &opts, u);
        let mut warnings = mtlc::diag::Diagnostics::new();
        recheck_initial(&analysed, spec, &opts, &x, &mut warnings).expect("re-checks")
    };
    let near = check(&[1e6 - 1e-3, 0.0]);
    assert!(
        near.check.robustness.weak < -1e-6,
        "{:?}",
        near.check.robustness
    );
    assert!(near.satisfied, "relative {}", near.relative_weak);
    assert!(near.relative_weak > -1e-9, "{}", near.relative_weak);
    let zero = check(&[0.0, 0.0]);
    assert!(!zero.satisfied, "relative {}", zero.relative_weak);
    assert!(zero.relative_weak < -0.4, "{}", zero.relative_weak);
    // The same absolute miss where the numbers are of order 1 is a real miss.
    let small = std::fs::read_to_string("tests/fixtures/robust/large_scale_plan.mtl")
        .unwrap()
        .replace("lo [1e6], hi [2e6]", "lo [1], hi [2]");
    let analysed = mtlc::compile(&small).expect("compiles");
    let x = plan_point(&analysed, spec, &opts, &[1.0 - 1e-3, 0.0]);
    let mut warnings = mtlc::diag::Diagnostics::new();
    let miss = recheck_initial(&analysed, spec, &opts, &x, &mut warnings).expect("re-checks");
    assert!(!miss.satisfied, "relative {}", miss.relative_weak);
    // The absolute floor: a miss of 1e-7 passes at any scale.
    let x = plan_point(&analysed, spec, &opts, &[1.0 - 1e-7, 0.0]);
    let floor = recheck_initial(&analysed, spec, &opts, &x, &mut warnings).expect("re-checks");
    assert!(floor.satisfied, "relative {}", floor.relative_weak);
}

/// Issue 12, item 5: a plan that misses its spec when re-checked is numerical trouble (E0681,
/// exit 5 in `mtlc synth`), not a bug. Tested on a constructed plan (zero inputs on
/// `scaled_miss.mtl`, 2 short of the goal), so a solver that finds a real plan there cannot
/// turn this test red.
#[test]
fn a_plan_that_misses_fails_its_recheck_with_e0681() {
    use mtlc::synth::{SynthOptions, recheck_failure, recheck_initial};
    let path = "tests/fixtures/robust/scaled_miss.mtl";
    let (text, analysed, spec) = first_spec(path);
    let opts = SynthOptions::default();
    let x = plan_point(&analysed, spec, &opts, &[0.0; 8]);
    let mut warnings = mtlc::diag::Diagnostics::new();
    let plan = recheck_initial(&analysed, spec, &opts, &x, &mut warnings).expect("re-checks");
    assert!(!plan.satisfied);
    assert_eq!(plan.check.robustness.weak, -2.0);
    let d = recheck_failure(&analysed.mission, "reach", &plan);
    assert_eq!(d.code.as_str(), "E0681");
    let renderer = mtlc::cli::Renderer::new(mtlc::cli::ErrorFormat::Human, mtlc::cli::Color::Never);
    let shown = renderer.render(&d.into(), path, &text);
    assert!(!shown.contains("a bug in mtlc"), "{shown}");
    insta::assert_snapshot!("recheck_fails_on_a_constructed_plan", shown);
}
