//! Every shipped objective (`examples/objectives/*.mtl`): the solved plan's objective equals the
//! objective recomputed here from the plan — effort and quadratic terms from its inputs and the
//! states they drive, robustness from the checker — and, with the `highs` feature, the LP and
//! MPS files `mtlc emit` writes give HiGHS the same optimum.

use mtlc::analysis::Analysed;
use mtlc::ir::{Norm, Objective, SpecId, Term, View};
use mtlc::synth::{PlanReport, SynthOptions, plan_once};
use nalgebra::DVector;

const EXAMPLES: [&str; 7] = [
    "effort_weighted",
    "effort_inf",
    "effort_two",
    "quadratic",
    "robustness",
    "floor",
    "weighted_sum",
];

fn path(name: &str) -> String {
    format!(
        "{}/examples/objectives/{name}.mtl",
        env!("CARGO_MANIFEST_DIR")
    )
}

fn analysed(name: &str) -> Analysed {
    let src = std::fs::read_to_string(path(name)).expect("the example is readable");
    mtlc::compile(&src).unwrap_or_else(|d| panic!("{name}: {d:?}"))
}

/// Solved to optimality (a gap of 1e-9), with the mission's own objective.
fn solve(a: &Analysed) -> PlanReport {
    let opts = SynthOptions {
        rel_gap: 1e-9,
        ..SynthOptions::default()
    };
    plan_once(a, SpecId::from_index(0), &opts).expect("plans")
}

/// Σ weight·term of the plan, computed from its inputs, the states they drive and the
/// checker's robustness — independently of the encoder.
fn recomputed(a: &Analysed, objective: &Objective, report: &PlanReport) -> f64 {
    let plan = report.plan.as_ref().expect("a plan");
    let relay = a.mission.relay.as_ref().expect("a relay");
    let (ad, bd) = a.report.relay_discrete().expect("a discrete relay");
    let mut xs = Vec::new();
    let mut x: DVector<f64> = relay.x0.clone();
    for u in &plan.inputs {
        x = ad * &x + bd * u;
        xs.push(x.clone());
    }
    let mut total = 0.0;
    for t in &objective.terms {
        let value = match &t.term {
            Term::Effort { norm, weights } => plan
                .inputs
                .iter()
                .map(|u| {
                    let wu = u
                        .iter()
                        .enumerate()
                        .map(|(k, v)| weights.get(k).copied().unwrap_or(1.0) * v.abs());
                    match norm {
                        Norm::L1 => wu.sum::<f64>(),
                        Norm::L2 => wu.map(|v| v * v).sum::<f64>().sqrt(),
                        Norm::LInf => wu.fold(0.0, f64::max),
                    }
                })
                .sum(),
            Term::Quadratic { q, r } => {
                let xq: f64 = xs.iter().map(|x| (x.transpose() * q * x)[0]).sum();
                let ur: f64 = plan.inputs.iter().map(|u| (u.transpose() * r * u)[0]).sum();
                xq + ur
            }
            Term::Robustness(View::Weak) => plan.check.robustness.weak,
            Term::Robustness(View::Strong) => plan.check.robustness.strong,
        };
        total += t.weight * value;
    }
    total
}

#[test]
fn every_objective_is_what_the_plan_costs() {
    for name in EXAMPLES {
        let a = analysed(name);
        let objective = a
            .mission
            .objective
            .as_ref()
            .expect("declared")
            .value
            .clone();
        let report = solve(&a);
        let plan = report.plan.as_ref().unwrap_or_else(|| {
            panic!("{name}: no plan ({})", report.solve.status);
        });
        assert!(plan.satisfied, "{name}: the plan fails its spec");
        let solved = report.solve.objective.expect("an objective");
        let mine = recomputed(&a, &objective, &report);
        // The planning margin tightens every predicate by 1e-6 (1 + |b|), so a maximised
        // robustness sits that much below the plan's.
        assert!(
            (solved - mine).abs() <= 1e-4 * (1.0 + mine.abs()),
            "{name}: solver {solved}, recomputed {mine}"
        );
        if let Some(f) = objective.floor {
            assert!(
                plan.check.robustness.weak >= f.min - 1e-6,
                "{name}: below the floor"
            );
        }
    }
}

#[test]
fn the_robustness_objective_beats_the_effort_plan_and_the_floor_costs_effort() {
    let robust = solve(&analysed("robustness"));
    let rho = robust.plan.as_ref().expect("a plan").check.robustness.weak;
    // The goal box is 1 × 1: no plan is deeper than 0.5 inside it.
    assert!((rho - 0.5).abs() < 1e-4, "ρ_W = {rho}");
    let effort = solve(&analysed("effort_weighted"));
    let rho_effort = effort.plan.as_ref().expect("a plan").check.robustness.weak;
    assert!(
        rho_effort < rho - 0.1,
        "the cheapest plan skims the boundary: {rho_effort}"
    );
    let floor = solve(&analysed("floor"));
    let plan = floor.plan.as_ref().expect("a plan");
    assert!(plan.check.robustness.weak >= 0.25 - 1e-6);
    let mut plain = analysed("floor");
    plain.mission.objective = None;
    let cheap = solve(&plain).solve.objective.expect("an objective");
    let margin = floor.solve.objective.expect("an objective");
    assert!(
        margin > cheap + 1e-3,
        "a floor costs effort: {margin} vs {cheap}"
    );
}

/// `mtlc emit`'s LP and MPS files, read back by HiGHS, have the built-in solver's optimum
/// (the 2-norm effort has cones, which these formats cannot carry).
#[cfg(feature = "highs")]
#[test]
fn emitted_files_give_highs_the_same_optimum() {
    use mtlc::highs::{HighsOptions, HighsStatus, solve_file};
    let dir = std::env::temp_dir().join(format!("mtlc-objectives-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    for name in EXAMPLES.iter().filter(|n| **n != "effort_two") {
        let a = analysed(name);
        let ours = solve(&a).solve.objective.expect("an objective");
        for format in ["lp", "mps"] {
            let (mut out, mut err) = (Vec::new(), Vec::new());
            let exit = mtlc::cli::run(
                ["mtlc", "emit", &path(name), "--format", format],
                &mut out,
                &mut err,
            );
            assert_eq!(
                exit,
                mtlc::cli::Exit::Valid,
                "{name}: {}",
                String::from_utf8_lossy(&err)
            );
            let file = dir.join(format!("{name}.{format}"));
            std::fs::write(&file, &out).expect("the model is written");
            let h = solve_file(
                &file,
                &HighsOptions {
                    mip_rel_gap: Some(1e-9),
                    // HiGHS's QP solver ends the quadratic examples 4e-6 short of its default
                    // 1e-7 and calls that a solve error; the planning margin is 1e-6 (1 + |b|).
                    primal_feasibility_tolerance: Some(1e-5),
                    ..HighsOptions::default()
                },
            )
            .unwrap_or_else(|d| panic!("{name}.{format}: {d:?}"));
            assert_eq!(h.status, HighsStatus::Optimal, "{name}.{format}");
            let theirs = h.objective.expect("an objective");
            assert!(
                (ours - theirs).abs() <= 1e-5 * (1.0 + ours.abs()),
                "{name}.{format}: built-in {ours}, HiGHS {theirs}"
            );
        }
    }
}
