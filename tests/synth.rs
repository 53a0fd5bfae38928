//! End-to-end tests of `mtlc emit` and `mtlc synth`: model snapshots of the shipped specs, the
//! history folding of `emit --at`, open-loop plans re-checked by the semantics checker, the
//! infeasible exit status and a deterministic closed loop.

use std::path::{Path, PathBuf};

use mtlc::analysis;
use mtlc::cli::{self, Exit};
use mtlc::ir::SpecId;
use mtlc::milp::encode::MarginScope;
use mtlc::synth::{self, SolveVerdict, SynthOptions};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Runs `mtlc` in-process with plain, colourless diagnostics.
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
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mtlc-synth-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[cfg(test)]
fn analysed(path: &Path, spec: &str) -> (analysis::Analysed, SpecId) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut mission = cli::front(&text).unwrap().mission;
    mission.specs.retain(|s| s.name.value == spec);
    assert_eq!(
        mission.specs.len(),
        1,
        "no spec `{spec}` in {}",
        path.display()
    );
    (analysis::analyse(mission).unwrap(), SpecId::from_index(0))
}

#[test]
fn emit_shipped_specs_at_short_horizon() {
    insta::glob!("../specs", "*.mtl", |p| {
        let rel = p.strip_prefix(root()).unwrap_or(p);
        let path = rel.to_str().unwrap();
        let (exit, out, err) = mtlc(&["emit", path, "-N", "4", "--format", "text"]);
        let summary: Vec<&str> = err.lines().filter(|l| l.starts_with("model:")).collect();
        if exit == Exit::Valid {
            assert_eq!(summary.len(), 1, "{err}");
            assert!(out.contains("dynamics"), "{out}");
        } else {
            assert!(summary.is_empty() && out.is_empty(), "{err}");
        }
        let shown = if exit == Exit::Valid {
            summary.join("\n")
        } else {
            err.clone()
        };
        insta::assert_snapshot!(format!("exit: {}\n{shown}\n{out}", exit.code()));
    });
}

const HISTORY: &str = "time,relay.x,relay.y,relay.u.ax,relay.u.ay
0,0,0,1,1
0.5,0.125,0.125,1,0
1,0.5,0.375,0,0
";

#[test]
fn emit_at_a_later_step_folds_the_history() {
    let dir = temp_dir("history");
    let csv = dir.join("history.csv");
    std::fs::write(&csv, HISTORY).unwrap();
    let spec = root().join("specs/reach_avoid.mtl");
    let (spec, csv) = (spec.to_str().unwrap(), csv.to_str().unwrap());
    let (exit0, out0, _) = mtlc(&["emit", spec, "-N", "4"]);
    let (exit2, out2, err2) = mtlc(&["emit", spec, "-N", "4", "--at", "2", "--trace", csv]);
    assert_eq!((exit0, exit2), (Exit::Valid, Exit::Valid), "{err2}");
    assert_ne!(out0, out2);
    insta::assert_snapshot!(out2);

    // The relay state at ℓ = 2 is replayed from the recorded inputs, and the past literals fold.
    let (a, id) = analysed(&root().join("specs/reach_avoid.mtl"), "reach_avoid");
    let trace = mtlc::semantics::Trace::parse(HISTORY).unwrap();
    let at = synth::situation_at(&a, &trace, 2, 4).unwrap();
    let (_, b_d) = a.report.relay_discrete().unwrap();
    let (ad, _) = a.report.relay_discrete().unwrap();
    let u0 = nalgebra::DVector::from_vec(vec![1.0, 1.0]);
    let u1 = nalgebra::DVector::from_vec(vec![1.0, 0.0]);
    let x1 = b_d * &u0;
    let x2 = ad * &x1 + b_d * &u1;
    assert!((at.x0.clone() - x2).norm() < 1e-12, "{}", at.x0);
    assert!(at.history.iter().all(|h| h.len() == 3));
    let enc0 = synth::encode_initial(
        &a,
        id,
        &SynthOptions {
            horizon: Some(4),
            ..SynthOptions::default()
        },
    )
    .unwrap();
    let enc2 = synth::encode_at(&a, id, &at, 4, &SynthOptions::default().encode).unwrap();
    assert!(
        enc2.stats.const_literals > enc0.stats.const_literals,
        "{} vs {}",
        enc2.stats.const_literals,
        enc0.stats.const_literals
    );
    let (exit, _, err) = mtlc(&["emit", spec, "-N", "4", "--at", "5", "--trace", csv]);
    assert_eq!(exit, Exit::Invalid);
    assert!(err.contains("E0676"), "{err}");
}

#[cfg(test)]
fn plan_weakly_satisfies(file: &str, spec: &str, n: u32) {
    let (a, id) = analysed(&root().join(file), spec);
    let opts = SynthOptions {
        horizon: Some(n),
        ..SynthOptions::default()
    };
    let rep = synth::plan_once(&a, id, &opts).unwrap();
    let plan = rep
        .plan
        .as_ref()
        .unwrap_or_else(|| panic!("{}", rep.render_text()));
    assert!(matches!(
        rep.solve.verdict,
        SolveVerdict::Optimal | SolveVerdict::Feasible
    ));
    assert_eq!(plan.inputs.len(), n as usize);
    assert_eq!(plan.outputs.len(), n as usize + 1);
    assert_eq!(plan.trace.len(), n as usize + 1);
    assert!(plan.satisfied, "{:?}", plan.check);
    // The relay's input bounds hold on the plan.
    let relay = a.mission.relay.as_ref().unwrap();
    for u in &plan.inputs {
        for (v, b) in u.iter().zip(&relay.input_bounds) {
            assert!(*v >= b.lo - 1e-6 && *v <= b.hi + 1e-6, "{v} outside {b:?}");
        }
    }
    // The plan's trace, read back through the CSV checker, gives exactly the same report: the
    // CSV's numbers round-trip.
    let csv = mtlc::semantics::Trace::parse(&plan.trace.to_csv()).unwrap();
    let report = mtlc::semantics::check_trace(&a.mission, &csv, Some(spec)).unwrap();
    assert_eq!(report.specs[0], plan.check);
}

#[test]
fn plans_for_past_and_next_specs_pass_the_checker() {
    // Each spec of the fixture uses one of X, Y, O, H, S; the solved plan is re-checked by the
    // checker (strong/weak verdicts from the trace), independently of the encoding.
    for spec in ["next", "previous", "once", "historically", "since"] {
        plan_weakly_satisfies("tests/fixtures/synth/past_and_next.mtl", spec, 10);
    }
}

#[test]
fn open_loop_plan_of_reach_avoid_weakly_satisfies_it() {
    plan_weakly_satisfies("specs/reach_avoid.mtl", "reach_avoid", 10);
}

#[test]
fn open_loop_plan_of_patrol_weakly_satisfies_it() {
    plan_weakly_satisfies("specs/patrol.mtl", "patrol", 12);
}

#[test]
fn unsatisfiable_spec_exits_infeasible() {
    let dir = temp_dir("unsat");
    let file = dir.join("unsat.mtl");
    let text = std::fs::read_to_string(root().join("specs/reach_avoid.mtl")).unwrap()
        + "region far = box(lo [3, 3], hi [4, 4]);\nspec unreachable = F[0, 3] (relay in far);\n";
    std::fs::write(&file, text).unwrap();
    let (exit, out, err) = mtlc(&["synth", file.to_str().unwrap(), "--spec", "unreachable"]);
    assert_eq!(exit, Exit::Infeasible, "{out}\n{err}");
    assert_eq!(exit.code(), 4);
    assert!(out.contains("status: infeasible"), "{out}");
    assert!(!out.contains("inputs ["), "{out}");
    assert!(!dir.join("plan.csv").exists());
}

#[test]
fn open_loop_writes_a_rechecked_plan_csv() {
    let dir = temp_dir("open");
    let spec = root().join("specs/reach_avoid.mtl");
    let (exit, out, err) = mtlc(&[
        "synth",
        spec.to_str().unwrap(),
        "-N",
        "6",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(exit, Exit::Valid, "{err}");
    assert!(
        out.contains("weakly satisfied within 1e-6 relative: yes"),
        "{out}"
    );
    let csv = std::fs::read_to_string(dir.join("plan.csv")).unwrap();
    assert!(
        csv.starts_with("time,relay.x,relay.y,relay.u.ax,relay.u.ay\n"),
        "{csv}"
    );
    assert_eq!(csv.lines().count(), 8);
    let (exit, out, err) = mtlc(&[
        "check",
        spec.to_str().unwrap(),
        "--trace",
        dir.join("plan.csv").to_str().unwrap(),
    ]);
    assert_eq!(exit, Exit::Valid, "{err}");
    assert!(out.contains("reach_avoid"), "{out}");
    assert!(
        out.contains("spec `reach_avoid`: undetermined"),
        "re-checked as planned: {out}"
    );
}

#[test]
fn closed_loop_is_weakly_satisfied_and_deterministic() {
    let fixture = root().join("tests/fixtures/synth/two_explorers.mtl");
    let mut runs = Vec::new();
    for k in 0..2 {
        let dir = temp_dir(&format!("closed{k}"));
        let (exit, out, err) = mtlc(&[
            "synth",
            fixture.to_str().unwrap(),
            "--simulate",
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert_eq!(exit, Exit::Valid, "{out}\n{err}");
        assert!(
            out.contains("weakly satisfied within 1e-6 relative: yes"),
            "{out}"
        );
        let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();
        let verdicts: serde_json::Value = serde_json::from_str(&read("verdicts.json")).unwrap();
        assert_eq!(verdicts["weakly_satisfied"], true, "{verdicts}");
        let explorers = verdicts["explorers"].as_array().unwrap();
        assert_eq!(explorers.len(), 2);
        for e in explorers {
            assert_eq!(e["gap_ok"], true, "{e}");
            assert!(e["services"].as_u64().unwrap() >= 1, "{e}");
        }
        assert!(verdicts["n_bar"].as_u64().is_some(), "{verdicts}");
        assert!(verdicts["effort_l1"].as_f64().unwrap() > 0.0, "{verdicts}");
        // The written trace re-checks to the verdict and robustness the run reported.
        let (exit, out, err) = mtlc(&[
            "check",
            fixture.to_str().unwrap(),
            "--trace",
            dir.join("trace.csv").to_str().unwrap(),
            "--format",
            "json",
        ]);
        assert_eq!(exit, Exit::Valid, "{err}");
        let checked: serde_json::Value = serde_json::from_str(&out).unwrap();
        let spec = checked["trace"]["specs"]
            .as_array()
            .unwrap()
            .iter()
            .find(|s| s["name"] == verdicts["spec"])
            .unwrap_or_else(|| panic!("{checked}"));
        assert_eq!(spec["verdict"], verdicts["verdict"], "{spec}\n{verdicts}");
        assert_eq!(
            spec["robustness"], verdicts["robustness"],
            "{spec}\n{verdicts}"
        );
        runs.push((
            read("trace.csv"),
            read("summary.json"),
            read("verdicts.json"),
        ));
    }
    assert_eq!(runs[0], runs[1]);
}

#[test]
fn closed_loop_report_compares_with_the_analysis_bounds() {
    let (a, id) = analysed(
        &root().join("tests/fixtures/synth/two_explorers.mtl"),
        "serve",
    );
    let (a_d, b_d) = a.report.relay_discrete().unwrap();
    let p: Vec<_> = (0..a.mission.models.len())
        .map(|i| {
            a.report
                .care(mtlc::ir::ModelId::from_index(i))
                .unwrap()
                .p
                .clone()
        })
        .collect();
    let setup = mtlc::sim::setup_from_mission(&a.mission, a_d, b_d, &p).unwrap();
    let mut planner = synth::MissionPlanner::new(&a, id, SynthOptions::default());
    let result = mtlc::sim::run(&setup, &mut planner).unwrap();
    let rep = synth::SimulationReport::new(&a, id, &result).unwrap();
    for (i, e) in rep.explorers.iter().enumerate() {
        let n = a
            .report
            .dwell_steps(mtlc::ir::ExplorerId::from_index(i))
            .unwrap();
        assert_eq!(e.dwell_bound, Some(n));
        assert_eq!(e.gap_ok, Some(e.largest_gap.max(e.open_gap) <= n as usize));
        assert_eq!(e.e1_ok, Some(e.max_e1 <= 1.0));
        assert!(e.lambda_rho_star.is_some_and(|l| l > 0.0));
    }
    assert_eq!(rep.samples, result.trace.len());
    assert!(rep.render_text().contains("spec `serve`"));
}

#[test]
fn debug_progress_and_check_trace_read_a_history() {
    let dir = temp_dir("progress");
    let csv = dir.join("history.csv");
    std::fs::write(&csv, HISTORY).unwrap();
    let spec = root().join("specs/reach_avoid.mtl");
    let (spec, csv) = (spec.to_str().unwrap(), csv.to_str().unwrap());
    let (exit, out, err) = mtlc(&["debug", "progress", spec, "--trace", csv, "--at", "1"]);
    assert_eq!(exit, Exit::Valid, "{err}");
    assert!(out.starts_with("history: 2 of 3 samples\n"), "{out}");
    assert!(out.contains("spec `reach_avoid`"), "{out}");
    let (exit, out, err) = mtlc(&["check", spec, "--trace", csv, "--format", "json"]);
    assert_eq!(exit, Exit::Valid, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(doc["trace"]["samples"], 3, "{doc}");
    assert_eq!(doc["trace"]["specs"][0]["name"], "reach_avoid");
}

#[test]
fn option_values_are_checked() {
    let spec = root().join("specs/reach_avoid.mtl");
    let spec = spec.to_str().unwrap();
    let (exit, _, err) = mtlc(&["emit", spec, "--distance", "polyhedral:2", "--norm", "1"]);
    assert_eq!(exit, Exit::Invalid, "{err}");
    assert!(err.contains("E0407"), "{err}");
    let (exit, _, err) = mtlc(&["emit", spec, "--distance", "sphere"]);
    assert_eq!(exit, Exit::Usage, "{err}");
    let (exit, _, err) = mtlc(&["synth", spec, "--simulate", "--termination", "settled:0"]);
    assert_eq!(exit, Exit::Usage, "{err}");
    let (exit, _, err) = mtlc(&["synth", spec, "--gap", "-1"]);
    assert_eq!(exit, Exit::Usage, "{err}");
    let (exit, _, err) = mtlc(&["emit", spec, "--spec", "nope"]);
    assert_eq!(exit, Exit::Usage, "{err}");
    assert!(err.contains("E0222"), "{err}");
    let (exit, out, err) = mtlc(&["emit", spec, "-N", "3", "--norm", "2", "--format", "lp"]);
    assert_eq!(exit, Exit::Invalid, "{out}{err}");
    assert!(err.contains("E0457"), "{err}");
    let (exit, out, _) = mtlc(&["emit", spec, "-N", "3", "--format", "lp"]);
    assert_eq!(exit, Exit::Valid);
    assert!(
        out.contains("Subject To") || out.contains("subject to"),
        "{out}"
    );
}

#[cfg(not(feature = "highs"))]
#[test]
fn highs_without_the_feature_is_a_usage_error() {
    let spec = root().join("specs/reach_avoid.mtl");
    let (exit, _, err) = mtlc(&[
        "synth",
        spec.to_str().unwrap(),
        "-N",
        "3",
        "--solver",
        "highs",
    ]);
    assert_eq!(exit, Exit::Usage, "{err}");
    assert!(err.contains("E0674"), "{err}");
}

/// `specs/paper3d.mtl` is `specs/paper.mtl` with the paper-literal service distance: the same
/// lines after the header but for the `service over` declaration.
#[test]
fn paper3d_is_paper_with_the_3d_service_distance() {
    let body = |p: &str| -> Vec<String> {
        std::fs::read_to_string(root().join(p))
            .unwrap()
            .lines()
            .skip_while(|l| !l.starts_with("const g"))
            .map(str::to_owned)
            .collect()
    };
    let (planar, literal) = (body("specs/paper.mtl"), body("specs/paper3d.mtl"));
    assert_eq!(planar.len(), literal.len());
    let differ: Vec<_> = planar
        .iter()
        .zip(&literal)
        .filter(|(a, b)| a != b)
        .collect();
    assert_eq!(differ.len(), 1, "{differ:?}");
    assert_eq!(differ[0].0, "service over [x, y];");
    assert!(
        differ[0].1.starts_with("service over [x, y, z];"),
        "{}",
        differ[0].1
    );
}

/// The paper-literal 3-D service distance (`specs/paper3d.mtl`, planned with the margin on
/// complements only): the first plan at N = 8 services every explorer, each service from
/// directly above the estimate at z = 4 (D's floor, η above the explorers' plane), stays in D,
/// and passes the checker.
#[test]
fn paper3d_first_plan_services_only_from_z_4() {
    let (a, id) = analysed(&root().join("specs/paper3d.mtl"), "s1_phi1");
    let mut opts = SynthOptions {
        horizon: Some(8),
        ..SynthOptions::default()
    };
    opts.encode.margin_scope = MarginScope::Complements;
    let rep = synth::plan_once(&a, id, &opts).unwrap();
    let plan = rep
        .plan
        .as_ref()
        .unwrap_or_else(|| panic!("{}", rep.render_text()));
    assert!(plan.satisfied, "{:?}", plan.check);
    let col = |name: &str| -> Vec<f64> {
        plan.trace
            .column(name)
            .unwrap_or_else(|| panic!("no column {name}"))
            .to_vec()
    };
    let (x, y, z) = (col("relay.x"), col("relay.y"), col("relay.z"));
    assert!(z.iter().all(|&z| z >= 4.0 - 1e-6), "{z:?}");
    for e in ["e1", "e2", "e3"] {
        let (ex, ey, ez) = (
            col(&format!("{e}.est.x")),
            col(&format!("{e}.est.y")),
            col(&format!("{e}.est.z")),
        );
        let mut services = 0;
        for j in 0..z.len() {
            let h = (x[j] - ex[j]).hypot(y[j] - ey[j]);
            let d = h.hypot(z[j] - ez[j]);
            if d <= 4.0 + synth::CHECK_TOL {
                services += 1;
                assert!(
                    (z[j] - 4.0).abs() <= 1e-6,
                    "{e} serviced at step {j} from z = {}",
                    z[j]
                );
                assert!(
                    h <= 3e-3,
                    "{e} serviced at step {j} from {h} beside the estimate"
                );
            }
        }
        assert!(services > 0, "{e} is never serviced");
    }
}
