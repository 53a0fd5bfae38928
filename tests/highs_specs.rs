//! The shipped specs solved with HiGHS (feature `highs`): every spec's first receding-horizon
//! model at its mission horizon (N = 20 for the paper) yields a plan that weakly satisfies the
//! spec under the independent semantics; the built-in branch-and-bound and HiGHS agree on the
//! optimum of every paper spec's linear model (at a horizon the built-in solver closes); and the Scenario I model read back from mtlc's
//! LP and MPS files has the in-memory optimum.
#![cfg(feature = "highs")]

use std::path::PathBuf;
use std::time::Duration;

use mtlc::analysis::{Analysed, analyse};
use mtlc::highs::{self, HighsOptions, HighsStatus};
use mtlc::ir::SpecId;
use mtlc::milp::{lp, mps};
use mtlc::synth::{PlanReport, SolveStatus, SolverKind, SynthOptions, encode_initial, plan_once};

fn analysed(path: &str) -> Analysed {
    let src = std::fs::read_to_string(path).expect("a shipped spec is readable");
    let lowered = mtlc::cli::front(&src).unwrap_or_else(|d| panic!("{d:?}"));
    analyse(lowered.mission).unwrap_or_else(|d| panic!("{d:?}"))
}

/// HiGHS stopping at its first plan: a relative gap of 1 accepts any incumbent, since the
/// relaxation bound of these big-M models is 0.
fn first_plan() -> SynthOptions {
    SynthOptions {
        solver: SolverKind::Highs,
        rel_gap: 1.0,
        time_limit: Some(Duration::from_secs(300)),
        ..SynthOptions::default()
    }
}

#[test]
fn every_shipped_spec_has_a_weakly_satisfying_plan() {
    for file in [
        "specs/paper.mtl",
        "specs/reach_avoid.mtl",
        "specs/patrol.mtl",
    ] {
        let a = analysed(file);
        for (i, spec) in a.mission.specs.iter().enumerate() {
            let report = plan_once(&a, SpecId::from_index(i), &first_plan())
                .unwrap_or_else(|d| panic!("{file} `{}`: {d:?}", spec.name.value));
            let plan = report.plan.unwrap_or_else(|| {
                panic!(
                    "{file} `{}`: no plan ({})",
                    spec.name.value, report.solve.status
                )
            });
            assert!(
                plan.check.verdict.weak(),
                "{file} `{}`: the plan is not weakly satisfying: {}",
                spec.name.value,
                plan.check.verdict.as_str()
            );
        }
    }
}

/// The horizon at which the built-in solver proves optimality of a paper spec in seconds: its
/// bound does not close the N = 20 models (docs/solver.md), Scenario I closes at N = 6 and
/// Scenario II (219 binaries at N = 20, the `!F G[0,k] (relay in E)` conjunct) only at N = 5.
/// `reach_avoid` and `patrol` are checked separately (below): their optimum is 0 below N ≈ 37
/// and 15 (the weak semantics drops obligations past the horizon) and the built-in tree does
/// not close them at their own N.
fn agreement_horizon(spec: &str) -> u32 {
    if spec.starts_with("s2_") { 5 } else { 6 }
}

/// The open-loop plan of `spec` with `solver`, a relative gap, a horizon (`None`: the
/// mission's) and a time limit in seconds.
fn plan(
    a: &Analysed,
    spec: SpecId,
    solver: SolverKind,
    rel_gap: f64,
    horizon: Option<u32>,
    secs: u64,
) -> PlanReport {
    let opts = SynthOptions {
        solver,
        rel_gap,
        horizon,
        time_limit: Some(Duration::from_secs(secs)),
        // The references are proofs: a time limit, not the default node limit, bounds them.
        node_limit: u64::MAX,
        ..SynthOptions::default()
    };
    plan_once(a, spec, &opts)
        .unwrap_or_else(|d| panic!("{}: {d:?}", a.mission.specs[spec.index()].name.value))
}

/// The report has a plan and the checker finds it weakly satisfying.
fn assert_weakly_satisfying(report: PlanReport, what: &str) {
    let plan = report.plan.unwrap_or_else(|| panic!("{what}: no plan"));
    assert!(
        plan.check.verdict.weak(),
        "{what}: the built-in plan is not weakly satisfying: {}",
        plan.check.verdict.as_str()
    );
}

#[test]
fn built_in_solver_and_highs_agree_on_every_paper_optimum() {
    let rel_gap = 1e-4;
    let file = "specs/paper.mtl";
    let a = analysed(file);
    for (i, spec) in a.mission.specs.iter().enumerate() {
        let name = &spec.name.value;
        let horizon = Some(agreement_horizon(name));
        let spec = SpecId::from_index(i);
        let built_in = plan(&a, spec, SolverKind::Bnb, rel_gap, horizon, 300);
        let reference = plan(&a, spec, SolverKind::Highs, rel_gap, horizon, 300);
        assert_eq!(
            built_in.solve.status,
            SolveStatus::Optimal,
            "{file} `{name}` (built-in)"
        );
        assert_eq!(
            reference.solve.status,
            SolveStatus::Optimal,
            "{file} `{name}` (HiGHS)"
        );
        let ours = built_in.solve.objective.expect("an optimum has a value");
        let theirs = reference.solve.objective.expect("an optimum has a value");
        let slack = rel_gap * theirs.abs().max(1.0) + 1e-6;
        assert!(
            (ours - theirs).abs() <= slack,
            "{file} `{name}`: built-in {ours} vs HiGHS {theirs}"
        );
        assert_weakly_satisfying(built_in, &format!("{file} `{name}`"));
    }
}

/// Where the built-in solver does not close the gap, HiGHS's optimum must still lie inside the
/// interval it reports: bound ≤ optimum ≤ objective.
#[test]
fn built_in_bound_and_plan_bracket_the_highs_optimum() {
    for file in ["specs/reach_avoid.mtl", "specs/patrol.mtl"] {
        let a = analysed(file);
        let spec = SpecId::from_index(0);
        let reference = plan(&a, spec, SolverKind::Highs, 1e-6, None, 300);
        assert_eq!(
            reference.solve.status,
            SolveStatus::Optimal,
            "{file} (HiGHS)"
        );
        let optimum = reference.solve.objective.expect("an optimum has a value");
        let built_in = plan(&a, spec, SolverKind::Bnb, 1e-4, None, 10);
        let objective = built_in
            .solve
            .objective
            .expect("the built-in solver finds a plan");
        let bound = built_in
            .solve
            .bound
            .expect("the built-in solver reports a bound");
        let tol = 1e-6 * optimum.abs().max(1.0);
        assert!(
            bound <= optimum + tol && optimum <= objective + tol,
            "{file}: HiGHS optimum {optimum} outside the built-in [{bound}, {objective}]"
        );
        assert_weakly_satisfying(built_in, file);
    }
}

fn temp_file(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("mtlc-highs-specs-{}-{name}", std::process::id()))
}

#[test]
fn scenario_one_lp_and_mps_read_back_with_the_same_optimum() {
    let a = analysed("specs/paper.mtl");
    let spec = SpecId::from_index(0);
    // N = 10 keeps the three exact solves to seconds; the file formats do not depend on N.
    let opts = SynthOptions {
        horizon: Some(10),
        ..SynthOptions::default()
    };
    let model = encode_initial(&a, spec, &opts)
        .expect("Scenario I encodes")
        .model;
    let exact = HighsOptions {
        mip_rel_gap: Some(1e-9),
        ..HighsOptions::default()
    };
    let memory = highs::solve(&model, &exact).expect("HiGHS solves the model");
    assert_eq!(memory.status, HighsStatus::Optimal);
    let optimum = memory.objective.expect("an optimum has a value");
    for (name, text) in [
        (
            "s1.lp",
            lp::to_lp(&model).expect("a linear model has an LP form"),
        ),
        (
            "s1.mps",
            mps::to_mps(&model, "s1_phi1").expect("a linear model has an MPS form"),
        ),
    ] {
        let path = temp_file(name);
        std::fs::write(&path, text).expect("the temp dir is writable");
        let read = highs::solve_file(&path, &exact).expect("HiGHS reads the file");
        let _ = std::fs::remove_file(&path);
        assert_eq!(read.status, HighsStatus::Optimal, "{name}");
        let got = read.objective.expect("an optimum has a value");
        assert!(
            (got - optimum).abs() <= 1e-6 * optimum.abs().max(1.0),
            "{name}: {got} vs {optimum}"
        );
    }
}
