//! The closed loop as a person runs it: Ctrl-C leaves a consistent partial `--out`, `--out` is
//! checked before the first solve, `--seeds` runs the same unit of work as `--seed`, the
//! paper's stop rule gives a prefix of the settled run (what `summarize` reports at N̄), and
//! the same run twice at once on a loaded machine writes byte-identical folders.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use mtlc::cli::{self, Exit};

#[cfg(test)]
fn fixture() -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/synth/two_explorers.mtl")
        .to_str()
        .unwrap()
        .to_owned()
}

#[cfg(test)]
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mtlc-loop-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[cfg(test)]
fn mtlc(args: &[&str]) -> (Exit, String, String) {
    let mut full = vec!["mtlc", "--color", "never", "--error-format", "plain"];
    full.extend_from_slice(args);
    let (mut out, mut err) = (Vec::new(), Vec::new());
    let exit = cli::run(full, &mut out, &mut err);
    (
        exit,
        String::from_utf8_lossy(&out).into_owned(),
        String::from_utf8_lossy(&err).into_owned(),
    )
}

#[cfg(test)]
fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[cfg(test)]
fn rows(path: &Path) -> usize {
    std::fs::read_to_string(path).unwrap().lines().count() - 1
}

#[test]
fn sigint_leaves_a_consistent_partial_out() {
    let dir = temp_dir("sigint");
    let mut child = Command::new(env!("CARGO_BIN_EXE_mtlc"))
        .args(["synth", &fixture(), "--simulate", "--steps", "100000"])
        .args(["--termination", "settled:100000", "-v", "--out"])
        .arg(&dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    // Wait for two solves: the run is then past its first step.
    let mut solves = 0;
    while solves < 2 {
        let line = lines
            .next()
            .expect("stderr ended before two solves")
            .unwrap();
        solves += usize::from(line.starts_with("solve at step"));
    }
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let drain = std::thread::spawn(move || lines.map_while(Result::ok).collect::<Vec<_>>());
    let started = Instant::now();
    let code = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s.code();
        }
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "no exit after SIGINT"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    let err = drain.join().unwrap().join("\n");
    assert_eq!(code, Some(130), "{err}");
    assert!(err.contains("interrupted at step"), "{err}");
    let summary = json(&dir.join("summary.json"));
    assert_eq!(summary["interrupted"], true, "{summary}");
    assert_eq!(summary["termination"]["rule"], "interrupted", "{summary}");
    let last = summary["last_step"].as_u64().unwrap() as usize;
    assert_eq!(rows(&dir.join("trace.csv")), last + 1);
    let solves = summary["solves"].as_u64().unwrap() as usize;
    assert!(solves >= 2, "{summary}");
    assert_eq!(rows(&dir.join("solves.csv")), solves);
    assert_eq!(json(&dir.join("verdicts.json"))["last_step"], last as u64);
    for f in ["fig_inputs.svg", "fig_plan.svg", "fig_e1.svg", "fig_e2.svg"] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(
        html.contains("interrupted"),
        "report.html does not say interrupted"
    );
}

#[test]
fn report_html_is_self_contained_with_the_figures_and_the_command() {
    let dir = temp_dir("html");
    let (exit, _, err) = mtlc(&[
        "synth",
        &fixture(),
        "--simulate",
        "-q",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(exit, Exit::Valid, "{err}");
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert_eq!(html.matches("<svg ").count(), 4);
    for f in ["fig_inputs.svg", "fig_plan.svg", "fig_e1.svg", "fig_e2.svg"] {
        let svg = std::fs::read_to_string(dir.join(f)).unwrap();
        assert!(html.contains(svg.trim_end()), "{f} is not inline");
    }
    assert!(
        html.contains("mtlc --color never --error-format plain synth"),
        "no command line"
    );
    assert!(
        html.contains("<td>a</td>") && html.contains("Λ(ρ*)"),
        "no verdict table"
    );
    // Nothing is fetched: no attribute points anywhere, no script.
    for bad in ["src=", "href=", "<script", "@import", "url("] {
        assert!(!html.contains(bad), "report.html has `{bad}`");
    }
    let svg = std::fs::read_to_string(dir.join("fig_plan.svg")).unwrap();
    assert!(
        svg.contains("x (m)") && svg.contains("service (R = 3)"),
        "{svg}"
    );
    // Service instants are drawn: the fixture services both explorers.
    assert!(
        svg.matches("stroke-dasharray=\"2 2\"").count() >= 2,
        "no R circle at services"
    );
}

#[test]
fn out_is_checked_before_the_first_solve() {
    let dir = temp_dir("outfile");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let (exit, out, err) = mtlc(&[
        "synth",
        &fixture(),
        "--simulate",
        "-v",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert_eq!(exit, Exit::Usage, "{err}");
    assert!(err.contains("E0675") && err.contains("is a file"), "{err}");
    assert!(
        !err.contains("solve at step") && out.is_empty(),
        "{out}{err}"
    );
}

#[test]
fn seeds_run_the_unit_of_work_of_seed_and_summarize_merges_them() {
    let dir = temp_dir("seeds");
    let d = dir.to_str().unwrap();
    let (exit, out, err) = mtlc(&[
        "synth",
        &fixture(),
        "--simulate",
        "--seeds",
        "1..2",
        "--jobs",
        "2",
        "-q",
        "--out",
        d,
    ]);
    assert_eq!(exit, Exit::Valid, "{err}");
    assert_eq!(
        out.lines().filter(|l| l.contains("/seed-")).count(),
        2,
        "{out}"
    );
    assert!(out.contains("2 runs: φ weakly satisfied in 2"), "{out}");
    let single = temp_dir("seed2");
    let (exit, _, err) = mtlc(&[
        "synth",
        &fixture(),
        "--simulate",
        "--seed",
        "2",
        "-q",
        "--out",
        single.to_str().unwrap(),
    ]);
    assert_eq!(exit, Exit::Valid, "{err}");
    let read = |p: PathBuf| std::fs::read_to_string(p).unwrap();
    assert_eq!(
        read(single.join("trace.csv")),
        read(dir.join("seed-2/trace.csv"))
    );
    assert_ne!(
        read(dir.join("seed-1/trace.csv")),
        read(dir.join("seed-2/trace.csv"))
    );
    let (exit, table, err) = mtlc(&["summarize", d]);
    assert_eq!(exit, Exit::Valid, "{err}");
    assert_eq!(table, read(dir.join("runs.md")));
    let (exit, _, err) = mtlc(&["summarize", single.join("trace.csv").to_str().unwrap()]);
    assert_eq!(exit, Exit::Usage, "{err}");
    assert!(err.contains("E0678"), "{err}");
}

#[test]
fn the_paper_rule_run_is_the_settled_run_up_to_n_bar() {
    let paper = temp_dir("paper");
    let settled = temp_dir("settled");
    for (dir, rule) in [(&paper, "paper"), (&settled, "settled:5")] {
        let (exit, _, err) = mtlc(&[
            "synth",
            &fixture(),
            "--simulate",
            "-q",
            "--termination",
            rule,
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert_eq!(exit, Exit::Valid, "{err}");
    }
    let p = std::fs::read_to_string(paper.join("trace.csv")).unwrap();
    let s = std::fs::read_to_string(settled.join("trace.csv")).unwrap();
    let n_bar = json(&paper.join("summary.json"))["n_bar"].as_u64().unwrap() as usize;
    assert_eq!(p.lines().count(), n_bar + 2);
    assert!(s.lines().count() > p.lines().count());
    // Rows 0..N̄−1 agree; row N̄'s input may not (the settled run may re-solve at N̄), which is
    // why the effort to N̄ takes the input the plan held there before any re-solve.
    let head = |t: &str| {
        t.lines()
            .take(n_bar + 1)
            .map(str::to_owned)
            .collect::<Vec<_>>()
    };
    assert_eq!(head(&p), head(&s));
    let (_, out, _) = mtlc(&[
        "summarize",
        "--format",
        "json",
        paper.to_str().unwrap(),
        settled.to_str().unwrap(),
    ]);
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    let runs = doc["runs"].as_array().unwrap();
    assert_eq!(runs[0]["effort_at_n_bar"], runs[1]["effort_at_n_bar"]);
    assert_eq!(runs[0]["solves"], runs[1]["solves_at_n_bar"], "{doc}");
}

#[test]
fn single_agent_missions_run_receding_horizon_control() {
    let spec = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("specs/reach_avoid.mtl");
    let spec = spec.to_str().unwrap();
    let mut runs = Vec::new();
    for every in ["1", "3"] {
        let dir = temp_dir(&format!("alone{every}"));
        let (exit, out, err) = mtlc(&[
            "synth",
            spec,
            "-N",
            "6",
            "--time-limit",
            "5",
            "--simulate",
            "--steps",
            "6",
            "--resolve-every",
            every,
            "-q",
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert_eq!(exit, Exit::Valid, "{out}{err}");
        let summary = json(&dir.join("summary.json"));
        assert_eq!(summary["termination"]["rule"], "step_limit", "{summary}");
        assert!(summary["n_bar"].is_null(), "{summary}");
        let verdicts = json(&dir.join("verdicts.json"));
        assert_eq!(verdicts["weakly_satisfied"], true, "{verdicts}");
        assert!(!dir.join("fig_e1.svg").exists());
        runs.push(summary["solves"].as_u64().unwrap());
    }
    // Every step from 0 to 5 re-solves; every third step: 0 and 3.
    assert_eq!(runs, [6, 2]);
}

#[test]
fn a_single_agent_run_stops_once_the_spec_is_decided() {
    let dir = temp_dir("decided");
    std::fs::create_dir_all(&dir).unwrap();
    let mission = dir.join("reach.mtl");
    std::fs::write(
        &mission,
        "param Ts = 1;\nparam N = 4;\nrelay { states x, y; inputs ux, uy; outputs x, y; A = [0, 0; 0, 0]; \
         B = [1, 0; 0, 1]; C = [1, 0; 0, 1]; x0 = [0, 0]; bounds inputs in [-1, 1]; }\n\
         spec reach = F[0, 8] (relay.x >= 2);\n",
    )
    .unwrap();
    let out_dir = dir.join("out");
    let (exit, out, err) = mtlc(&[
        "synth",
        mission.to_str().unwrap(),
        "--simulate",
        "--steps",
        "30",
        "-q",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert_eq!(exit, Exit::Valid, "{out}{err}");
    let summary = json(&out_dir.join("summary.json"));
    assert_eq!(summary["termination"]["rule"], "decided", "{summary}");
    assert_eq!(summary["termination"]["satisfied"], true, "{summary}");
    // The least-effort plans put the visit off while the window's end lies past ℓ + N, but the
    // window closes at step 8: the run is decided by then, long before the step limit.
    let last = summary["last_step"].as_u64().unwrap();
    assert!((2..=8).contains(&last), "{summary}");
    assert_eq!(
        json(&out_dir.join("verdicts.json"))["strongly_satisfied"],
        true
    );
}

/// Every file under `dir`, by path relative to it, with its bytes.
#[cfg(test)]
fn files(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                todo.push(p);
            } else {
                out.push((
                    p.strip_prefix(dir).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                ));
            }
        }
    }
    out.sort();
    out
}

/// The default stopping rule counts work (nodes), not seconds: the same closed loop run twice
/// at once, beside a thread that burns a core, gives the same `--out` folder byte for byte —
/// every file, `solves.csv` and `report.html` included.
#[test]
fn the_same_closed_loop_twice_under_load_writes_identical_folders() {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, Ordering};
    let base = temp_dir("twice");
    let spec = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("specs/paper.mtl");
    let stop = Arc::new(AtomicBool::new(false));
    let burner = {
        let stop = Arc::clone(&stop);
        std::thread::spawn(move || {
            let mut x = 0u64;
            while !stop.load(Ordering::Relaxed) {
                x = std::hint::black_box(x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1));
            }
        })
    };
    // The same command line in two folders (`report.html` shows it): only the cwd differs.
    let runs: Vec<_> = ["a", "b"]
        .iter()
        .map(|d| {
            let cwd = base.join(d);
            std::fs::create_dir_all(&cwd).unwrap();
            Command::new(env!("CARGO_BIN_EXE_mtlc"))
                .current_dir(&cwd)
                .args([
                    "synth",
                    spec.to_str().unwrap(),
                    "--spec",
                    "s1_phi1",
                    "-N",
                    "8",
                ])
                .args(["--simulate", "--steps", "8", "-q", "--out", "out"])
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    let outputs: Vec<_> = runs
        .into_iter()
        .map(|c| c.wait_with_output().unwrap())
        .collect();
    stop.store(true, Ordering::Relaxed);
    burner.join().unwrap();
    let err = |k: usize| String::from_utf8_lossy(&outputs[k].stderr).into_owned();
    assert_eq!(outputs[0].status.code(), Some(0), "{}", err(0));
    assert_eq!(outputs[1].status.code(), Some(0), "{}", err(1));
    assert_eq!(outputs[0].stdout, outputs[1].stdout);
    let (a, b) = (files(&base.join("a/out")), files(&base.join("b/out")));
    let names = |f: &[(PathBuf, Vec<u8>)]| f.iter().map(|(p, _)| p.clone()).collect::<Vec<_>>();
    assert_eq!(names(&a), names(&b));
    assert!(a.len() >= 10, "{:?}", names(&a));
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        assert!(x == y, "`{}` differs between the two runs", name.display());
    }
    let summary = json(&base.join("a/out/summary.json"));
    assert_eq!(
        summary["meta"]["solve_limits"]["node_limit"],
        mtlc::synth::DEFAULT_NODE_LIMIT
    );
    assert!(summary["meta"]["solve_limits"]["time_limit_s"].is_null());
    assert!(summary["solves"].as_u64().unwrap() >= 1, "{summary}");
    std::fs::remove_dir_all(&base).unwrap();
}
