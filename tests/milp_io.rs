//! Model validation and the text, LP, MPS and JSON writers on hand-built models; with the
//! `highs` feature, the HiGHS backend on small models with known optima, on files written by
//! mtlc, and on a model its presolve calls infeasible that is feasible within tolerances (the
//! re-solve with presolve off).

use mtlc::diag::{Diagnostic, codes};
use mtlc::milp::{
    LinExpr, Model, Role, RowOrigin, Sense, VarId, VarKind, is_valid_name, json, lp, mps, print,
};

fn origin(role: Role, time: Option<u32>) -> RowOrigin {
    RowOrigin {
        role,
        node: None,
        time,
    }
}

/// A MILP with binaries, a fixed binary, equality rows, row and objective constants, a free
/// variable, one-sided infinite bounds and a variable used nowhere.
fn milp_model() -> Model {
    let mut m = Model::new();
    let x = m.add_var("x", VarKind::Continuous, 0.0, 4.0);
    let y = m.add_var("y", VarKind::Continuous, f64::NEG_INFINITY, f64::INFINITY);
    let z = m.add_var("z", VarKind::Continuous, f64::NEG_INFINITY, 3.0);
    let b1 = m.add_var("b_goal_1", VarKind::Binary, 0.0, 1.0);
    let b2 = m.add_var("b_goal_2", VarKind::Binary, 0.0, 1.0);
    let b3 = m.add_var("b_fixed", VarKind::Binary, 1.0, 1.0);
    m.add_var("unused", VarKind::Continuous, -1.5, f64::INFINITY);
    m.add_row(
        "dyn_1",
        origin(Role::Dynamics, Some(1)),
        LinExpr::from_terms([(y, 1.0), (x, -1.0)], 0.5),
        Sense::Eq,
        0.0,
    );
    m.add_row(
        "goal_1",
        origin(Role::Predicate, Some(1)),
        LinExpr::from_terms([(x, 1.0), (b1, 10.0)], 0.0),
        Sense::Le,
        12.0,
    );
    m.add_row(
        "goal_2",
        origin(Role::Predicate, Some(2)),
        LinExpr::from_terms([(z, -1.0), (b2, 10.0)], -2.0),
        Sense::Le,
        6.0,
    );
    m.add_row(
        "or_goal",
        origin(Role::Or, None),
        LinExpr::from_terms([(b1, -1.0), (b2, -1.0), (b3, -1.0)], 0.0),
        Sense::Le,
        -2.0,
    );
    m.add_row(
        "dist_bound",
        origin(Role::Bound, None),
        LinExpr::from_terms([(y, 1.0), (z, 1.0)], 0.0),
        Sense::Le,
        1.0 / 3.0,
    );
    m.objective.linear =
        LinExpr::from_terms([(x, -1.0), (y, 0.25), (z, -2.0), (b1, 1.0), (b2, 3.0)], 7.0);
    m
}

/// A continuous convex QP: min x² + x·y + y² − 3x + 5 with x in [−10, 10] and y free.
fn qp_model() -> Model {
    let mut m = Model::new();
    let x = m.add_var("x", VarKind::Continuous, -10.0, 10.0);
    let y = m.add_var("y", VarKind::Continuous, f64::NEG_INFINITY, f64::INFINITY);
    m.add_row(
        "cap",
        origin(Role::Bound, None),
        LinExpr::from_terms([(x, 1.0), (y, 1.0)], 0.0),
        Sense::Le,
        100.0,
    );
    m.objective.linear = LinExpr::from_terms([(x, -3.0)], 5.0);
    m.objective.quadratic = vec![(x, x, 1.0), (x, y, 1.0), (y, y, 1.0)];
    m
}

/// A model with a distance cone ‖(px − 1, py + 2)‖ ≤ d and an objective norm row.
fn cone_model() -> Model {
    let mut m = Model::new();
    let px = m.add_var("px", VarKind::Continuous, -5.0, 5.0);
    let py = m.add_var("py", VarKind::Continuous, -5.0, 5.0);
    let d = m.add_var("d", VarKind::Continuous, 0.0, f64::INFINITY);
    let b = m.add_var("b_near_0", VarKind::Binary, 0.0, 1.0);
    m.add_cone(
        "near_0",
        origin(Role::Predicate, Some(0)),
        LinExpr::term(d, 1.0),
        vec![
            LinExpr::from_terms([(px, 1.0)], -1.0),
            LinExpr::from_terms([(py, 1.0)], 2.0),
        ],
    );
    m.add_row(
        "near_0_bigm",
        origin(Role::Predicate, Some(0)),
        LinExpr::from_terms([(d, 1.0), (b, 20.0)], 0.0),
        Sense::Le,
        21.0,
    );
    m.objective.linear = LinExpr::from_terms([(d, 1.0), (b, -1.0)], 0.0);
    m
}

fn expect_err(result: Result<String, Diagnostic>) -> Diagnostic {
    match result {
        Ok(text) => panic!("expected an error, got:\n{text}"),
        Err(d) => d,
    }
}

#[test]
fn text_milp() {
    insta::assert_snapshot!(print::to_text(&milp_model()));
}

#[test]
fn text_qp() {
    insta::assert_snapshot!(print::to_text(&qp_model()));
}

#[test]
fn text_cones() {
    insta::assert_snapshot!(print::to_text(&cone_model()));
}

#[test]
fn lp_milp() {
    insta::assert_snapshot!(lp::to_lp(&milp_model()).expect("valid model"));
}

#[test]
fn lp_qp() {
    insta::assert_snapshot!(lp::to_lp(&qp_model()).expect("valid model"));
}

#[test]
fn mps_milp() {
    insta::assert_snapshot!(mps::to_mps(&milp_model(), "milp").expect("valid model"));
}

#[test]
fn mps_qp() {
    insta::assert_snapshot!(mps::to_mps(&qp_model(), "qp").expect("valid model"));
}

#[test]
fn text_sections_follow_the_fixed_order() {
    let text = print::to_text(&milp_model());
    let order = [
        "dynamics:",
        "predicates:",
        "boolean:",
        "bounds:",
        "variable bounds:",
        "binaries:",
    ];
    let positions: Vec<usize> = order
        .iter()
        .map(|s| text.find(&format!("\n{s}\n")).expect(s))
        .collect();
    assert!(positions.windows(2).all(|w| w[0] < w[1]), "{text}");
    assert!(!text.contains("temporal:"), "empty sections are left out");
}

#[test]
fn writers_do_not_depend_on_term_order() {
    let a = milp_model();
    let mut b = milp_model();
    let reversed: Vec<(VarId, f64)> = b.rows[3].expr.terms().iter().rev().copied().collect();
    b.rows[3].expr = LinExpr::from_terms(reversed, 0.0);
    assert_eq!(lp::to_lp(&a).ok(), lp::to_lp(&b).ok());
    assert_eq!(mps::to_mps(&a, "m").ok(), mps::to_mps(&b, "m").ok());
    assert_eq!(print::to_text(&a), print::to_text(&b));
}

#[test]
fn lp_and_mps_refuse_cones() {
    for d in [
        expect_err(lp::to_lp(&cone_model())),
        expect_err(mps::to_mps(&cone_model(), "c")),
    ] {
        assert_eq!(d.code, codes::E0457_CONES_UNSUPPORTED);
        assert!(d.message.contains("`near_0`"), "{}", d.message);
        let help = d.help.unwrap_or_default();
        assert!(help.contains("--distance polyhedral"), "{help}");
        assert!(help.contains("--format json"), "{help}");
    }
}

#[test]
fn json_carries_cones_and_infinite_bounds() {
    let text = json::to_json(&cone_model()).expect("valid model");
    let v: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    assert_eq!(v["format"], "mtlc-milp");
    assert_eq!(v["version"], json::JSON_VERSION);
    assert_eq!(v["summary"]["cones"], 1);
    let d = &v["model"]["vars"][2];
    assert_eq!(d["name"], "d");
    assert_eq!(d["lo"], 0.0);
    assert!(d["hi"].is_null(), "+inf is null");
    let cone = &v["model"]["cones"][0];
    assert_eq!(cone["origin"]["role"], "predicate");
    assert_eq!(cone["xs"][1]["constant"], 2.0);
    assert_eq!(cone["xs"][1]["terms"][0][0], 1);
    assert_eq!(v["model"]["vars"][3]["kind"], "binary");
}

#[test]
fn json_is_deterministic() {
    let a = json::to_json(&milp_model()).expect("valid model");
    let b = json::to_json(&milp_model()).expect("valid model");
    assert_eq!(a, b);
    let v: serde_json::Value = serde_json::from_str(&a).expect("JSON");
    assert_eq!(v["model"]["rows"][0]["sense"], "eq");
    assert!(v["model"]["vars"][1]["lo"].is_null(), "-inf is null");
}

#[test]
fn summary_counts_and_displays() {
    let s = milp_model().summary();
    assert_eq!(
        (s.variables, s.binaries, s.rows, s.cones, s.nonzeros),
        (7, 3, 5, 0, 11)
    );
    assert_eq!(
        s.to_string(),
        "7 variables (3 binary), 5 rows, 0 cones, 11 non-zeros"
    );
    assert!(cone_model().summary().to_string().contains("1 cone,"));
}

#[test]
fn names_valid_for_lp_and_mps() {
    for ok in ["x", "x0_3(2)", "b_G1_4", "e1", "a.b", "z{1}"] {
        assert!(is_valid_name(ok), "{ok}");
    }
    for bad in [
        "", "x[2]", "a b", "1x", ".5", "x-y", "x+y", "a:b", "free", "INF", "End", "subject", "é",
    ] {
        assert!(!is_valid_name(bad), "{bad}");
    }
    assert!(!is_valid_name(&"x".repeat(256)));
}

fn validation_error(m: &Model) -> Diagnostic {
    match m.validate() {
        Ok(()) => panic!("expected a validation error"),
        Err(d) => d,
    }
}

#[test]
fn validation_rejects_bad_names() {
    let mut m = milp_model();
    m.vars[0].name = "x[0]".to_owned();
    let d = validation_error(&m);
    assert_eq!(d.code, codes::E0450_INVALID_NAME);
    assert!(d.message.contains("`x[0]`"), "{}", d.message);
    assert!(d.help.is_some());

    let mut m = milp_model();
    m.vars[1].name = "x".to_owned();
    assert_eq!(validation_error(&m).code, codes::E0451_DUPLICATE_NAME);

    let mut m = cone_model();
    m.rows[0].name = "near_0".to_owned();
    let d = validation_error(&m);
    assert_eq!(d.code, codes::E0451_DUPLICATE_NAME);
    assert!(d.help.unwrap_or_default().contains("rows and cones"));
}

#[test]
fn validation_rejects_bad_bounds() {
    let cases: [(usize, f64, f64); 4] = [
        (0, 5.0, 4.0),
        (0, f64::NAN, 1.0),
        (0, f64::INFINITY, f64::INFINITY),
        (1, f64::NEG_INFINITY, f64::NEG_INFINITY),
    ];
    for (i, lo, hi) in cases {
        let mut m = milp_model();
        m.vars[i].lo = lo;
        m.vars[i].hi = hi;
        let d = validation_error(&m);
        assert_eq!(d.code, codes::E0452_INVALID_BOUNDS, "[{lo}, {hi}]");
    }
    let mut m = milp_model();
    m.vars[3].lo = 0.5;
    let d = validation_error(&m);
    assert_eq!(d.code, codes::E0453_BINARY_BOUNDS);
    assert!(d.message.contains("`b_goal_1`") && d.message.contains("[0.5, 1]"));
}

#[test]
fn validation_rejects_non_finite_data_and_unknown_vars() {
    let mut m = milp_model();
    m.rows[1].rhs = f64::INFINITY;
    let d = validation_error(&m);
    assert_eq!(d.code, codes::E0454_NON_FINITE);
    assert!(d.message.contains("`goal_1`"), "{}", d.message);

    let mut m = milp_model();
    m.rows[2].expr.add_term(VarId(0), f64::NAN);
    assert_eq!(validation_error(&m).code, codes::E0454_NON_FINITE);

    let mut m = milp_model();
    m.objective.linear.add_constant(f64::NEG_INFINITY);
    assert_eq!(validation_error(&m).code, codes::E0454_NON_FINITE);

    let mut m = cone_model();
    m.cones[0].xs[0].add_term(VarId(99), 1.0);
    let d = validation_error(&m);
    assert_eq!(d.code, codes::E0455_UNKNOWN_VAR);
    assert!(d.message.contains("#99"), "{}", d.message);
}

#[test]
fn validation_rejects_malformed_quadratic_terms() {
    let mut m = qp_model();
    m.objective.quadratic = vec![(VarId(1), VarId(0), 1.0)];
    assert_eq!(validation_error(&m).code, codes::E0456_BAD_QUADRATIC);
    m.objective.quadratic = vec![(VarId(0), VarId(1), 1.0), (VarId(0), VarId(1), 2.0)];
    assert_eq!(validation_error(&m).code, codes::E0456_BAD_QUADRATIC);
    m.objective.quadratic = vec![(VarId(0), VarId(5), 1.0)];
    assert_eq!(validation_error(&m).code, codes::E0455_UNKNOWN_VAR);
}

#[test]
fn writers_validate_first() {
    let mut m = milp_model();
    m.vars[0].name = "bad name".to_owned();
    assert_eq!(expect_err(lp::to_lp(&m)).code, codes::E0450_INVALID_NAME);
    assert_eq!(
        expect_err(mps::to_mps(&m, "m")).code,
        codes::E0450_INVALID_NAME
    );
    assert_eq!(
        expect_err(json::to_json(&m)).code,
        codes::E0450_INVALID_NAME
    );
}

#[test]
fn objective_row_name_avoids_row_names() {
    let mut m = milp_model();
    m.rows[0].name = "obj".to_owned();
    let text = lp::to_lp(&m).expect("valid model");
    assert!(text.contains("\n obj_1: "), "{text}");
    let text = mps::to_mps(&m, "m").expect("valid model");
    assert!(text.contains("\n N obj_1\n"), "{text}");
}

#[test]
fn constant_rows_need_a_variable_in_lp() {
    let mut m = Model::new();
    m.add_row(
        "never",
        origin(Role::Predicate, None),
        LinExpr::constant(1.0),
        Sense::Le,
        0.0,
    );
    assert_eq!(expect_err(lp::to_lp(&m)).code, codes::E0458_EMPTY_ROW);
    let text = mps::to_mps(&m, "m").expect("MPS carries constant rows");
    assert!(text.contains(" RHS never -1\n"), "{text}");
}

#[cfg(feature = "highs")]
mod with_highs {
    use super::*;
    use mtlc::highs::{HighsOptions, HighsOutcome, HighsStatus, solve, solve_file};

    const TOL: f64 = 1e-6;

    fn optimal(outcome: &HighsOutcome) -> f64 {
        assert_eq!(outcome.status, HighsStatus::Optimal, "{outcome:?}");
        outcome.objective.expect("an optimal run has an objective")
    }

    /// The optimum of a pure binary model by enumeration, `None` if infeasible.
    fn brute_force(m: &Model) -> Option<f64> {
        let n = m.vars.len();
        (0..1u32 << n)
            .map(|bits| {
                (0..n)
                    .map(|i| f64::from((bits >> i) & 1))
                    .collect::<Vec<_>>()
            })
            .filter(|x| {
                m.vars
                    .iter()
                    .zip(x)
                    .all(|(v, &xi)| v.lo <= xi && xi <= v.hi)
            })
            .filter(|x| {
                m.rows.iter().all(|r| {
                    let lhs = r.expr.eval(x);
                    match r.sense {
                        Sense::Le => lhs <= r.rhs + TOL,
                        Sense::Eq => (lhs - r.rhs).abs() <= TOL,
                    }
                })
            })
            .map(|x| m.objective.linear.eval(&x))
            .min_by(f64::total_cmp)
    }

    /// A 0/1 knapsack with two capacity rows and a cardinality equality.
    fn knapsack() -> Model {
        let mut m = Model::new();
        let w1 = [3.0, 4.0, 2.0, 5.0, 1.0, 4.0];
        let w2 = [2.0, 1.0, 4.0, 3.0, 2.0, 2.0];
        let value = [6.0, 7.0, 3.0, 9.0, 2.0, 6.5];
        let b: Vec<VarId> = (0..w1.len())
            .map(|i| m.add_var(format!("b{i}"), VarKind::Binary, 0.0, 1.0))
            .collect();
        let row = |w: &[f64]| LinExpr::from_terms(b.iter().copied().zip(w.iter().copied()), 0.0);
        m.add_row("cap1", origin(Role::Bound, None), row(&w1), Sense::Le, 10.0);
        m.add_row("cap2", origin(Role::Bound, None), row(&w2), Sense::Le, 7.0);
        m.add_row(
            "three",
            origin(Role::And, None),
            row(&[1.0; 6]),
            Sense::Eq,
            3.0,
        );
        let neg: Vec<f64> = value.iter().map(|v| -v).collect();
        m.objective.linear = row(&neg);
        m
    }

    #[test]
    fn knapsack_matches_enumeration() {
        let m = knapsack();
        let expected = brute_force(&m).expect("feasible");
        let outcome = solve(&m, &HighsOptions::default()).expect("solves");
        assert!((optimal(&outcome) - expected).abs() < TOL, "{outcome:?}");
        let x = outcome.x.expect("solution");
        assert!((m.objective.linear.eval(&x) - expected).abs() < TOL);
        let bound = outcome.bound.expect("MIP dual bound");
        assert!(bound <= expected + TOL, "{bound} > {expected}");
    }

    #[test]
    fn mixed_model_solves_to_its_known_optimum() {
        // min −x − 2b + 1 s.t. x + b ≤ 2.5, 0 ≤ x ≤ 2, b binary: b = 1, x = 1.5, objective −2.5.
        let mut m = Model::new();
        let x = m.add_var("x", VarKind::Continuous, 0.0, 2.0);
        let b = m.add_var("b", VarKind::Binary, 0.0, 1.0);
        m.add_row(
            "cap",
            origin(Role::Bound, None),
            LinExpr::from_terms([(x, 1.0), (b, 1.0)], 0.0),
            Sense::Le,
            2.5,
        );
        m.objective.linear = LinExpr::from_terms([(x, -1.0), (b, -2.0)], 1.0);
        let outcome = solve(&m, &HighsOptions::default()).expect("solves");
        assert!((optimal(&outcome) + 2.5).abs() < TOL, "{outcome:?}");
        let sol = outcome.x.expect("solution");
        assert!((sol[0] - 1.5).abs() < TOL && (sol[1] - 1.0).abs() < TOL);
    }

    #[test]
    fn infeasible_and_unbounded_are_reported() {
        let mut m = knapsack();
        m.rows[2].rhs = 7.0;
        assert_eq!(brute_force(&m), None);
        let outcome = solve(&m, &HighsOptions::default()).expect("runs");
        assert_eq!(outcome.status, HighsStatus::Infeasible, "{outcome:?}");
        assert!(outcome.x.is_none() && outcome.objective.is_none());
        assert!(outcome.presolve_retried, "{outcome:?}");

        let mut m = Model::new();
        let y = m.add_var("y", VarKind::Continuous, f64::NEG_INFINITY, f64::INFINITY);
        m.objective.linear = LinExpr::term(y, 1.0);
        let outcome = solve(&m, &HighsOptions::default()).expect("runs");
        assert!(
            matches!(
                outcome.status,
                HighsStatus::Unbounded | HighsStatus::InfeasibleOrUnbounded
            ),
            "{outcome:?}"
        );
    }

    /// Index of `below` in [`floor_edge`]'s variables.
    const BELOW: usize = 2;

    /// The tolerance edge of `specs/paper3d.mtl`'s Scenario II φ¹ model at step 3 (N = 20,
    /// `--margin-on complements`; docs/experiments.md, Tables I and II at N = 20), cut down to
    /// one step of `!F G[0, 1] (relay in E)`: the relay's height z is at least 4 (on or above
    /// D's floor; implied by two rows, as the dynamics imply it in the mission's model, not a
    /// bound, which HiGHS's propagation would use to fix `below` at 0); `below` = 1 puts it
    /// under E's floor z = 4 by `margin`, z + (6 + margin)·below ≤ 10 (big-M 6, the mission's
    /// row `pred_a7n_t8_d4_f0`); the other way out of E is out of reach, z + 8·other ≤ 10; and
    /// one of the two must hold. With the planning margin of that row, 10⁻⁶ · (1 + 4), the
    /// model is feasible only within HiGHS's integrality tolerance (10⁻⁶): `below` =
    /// 6 / (6 + margin) ≈ 1 − 8.3·10⁻⁷, the value HiGHS gives the mission's binaries. With a
    /// margin of 0.5 it is infeasible.
    fn floor_edge(margin: f64) -> Model {
        let mut m = Model::new();
        let z = m.add_var("z", VarKind::Continuous, 0.0, 10.0);
        let y = m.add_var("y", VarKind::Continuous, -10.0, 10.0);
        let below = m.add_var("below", VarKind::Binary, 0.0, 1.0);
        let other = m.add_var("other", VarKind::Binary, 0.0, 1.0);
        assert_eq!(below.index(), BELOW);
        let row = |terms: &[(VarId, f64)]| LinExpr::from_terms(terms.iter().copied(), 0.0);
        let atom = || origin(Role::Predicate, None);
        m.add_row(
            "floor_a",
            atom(),
            row(&[(z, -1.0), (y, -1.0)]),
            Sense::Le,
            -4.0,
        );
        m.add_row(
            "floor_b",
            atom(),
            row(&[(z, -1.0), (y, 1.0)]),
            Sense::Le,
            -4.0,
        );
        let below_row = row(&[(z, 1.0), (below, 6.0 + margin)]);
        m.add_row("below", atom(), below_row, Sense::Le, 10.0);
        m.add_row(
            "other",
            atom(),
            row(&[(z, 1.0), (other, 8.0)]),
            Sense::Le,
            10.0,
        );
        let or = row(&[(below, -1.0), (other, -1.0)]);
        m.add_row("or", origin(Role::Or, None), or, Sense::Le, -1.0);
        m.objective.linear = row(&[(other, 1.0)]);
        m
    }

    /// A node limit, so that the runs stop whatever HiGHS does.
    fn few_nodes() -> HighsOptions {
        HighsOptions {
            node_limit: Some(10),
            ..HighsOptions::default()
        }
    }

    #[test]
    fn a_model_feasible_only_within_tolerances_is_re_solved_without_presolve() {
        let m = floor_edge(5e-6);
        let dir = temp_dir("edge");
        let path = dir.join("edge.mps");
        std::fs::write(&path, mps::to_mps(&m, "edge").expect("MPS")).expect("write");
        let in_memory = solve(&m, &few_nodes()).expect("runs");
        let from_file = solve_file(&path, &few_nodes()).expect("HiGHS reads the file");
        for (how, outcome) in [("in memory", in_memory), ("from MPS", from_file)] {
            assert!(
                !matches!(
                    outcome.status,
                    HighsStatus::Infeasible | HighsStatus::InfeasibleOrUnbounded
                ),
                "{how}: {outcome:?}"
            );
            assert!(outcome.presolve_retried, "{how}: {outcome:?}");
            let x = outcome.x.expect("a plan");
            assert!((x[BELOW] - 1.0).abs() <= 1e-6, "{how}: {x:?}");
        }
        std::fs::remove_dir_all(&dir).expect("clean up");
    }

    #[test]
    fn an_infeasible_model_is_still_infeasible_after_the_retry() {
        let outcome = solve(&floor_edge(0.5), &few_nodes()).expect("runs");
        assert_eq!(outcome.status, HighsStatus::Infeasible, "{outcome:?}");
        assert!(
            outcome.presolve_retried && outcome.x.is_none(),
            "{outcome:?}"
        );
        // A model HiGHS solves at once is solved once.
        let outcome = solve(&knapsack(), &few_nodes()).expect("solves");
        assert!(!outcome.presolve_retried, "{outcome:?}");
    }

    #[test]
    fn synth_reports_the_retry() {
        use mtlc::synth::{SolveVerdict, SolverKind, SynthOptions, solve_model};
        let opts = SynthOptions {
            solver: SolverKind::Highs,
            node_limit: 10,
            ..SynthOptions::default()
        };
        let solved = solve_model(&floor_edge(5e-6), &opts, None);
        assert_eq!(solved.verdict, SolveVerdict::Optimal, "{solved:?}");
        assert!(solved.presolve_retried, "{solved:?}");
        assert!(
            solved.render_text().contains("re-solved with presolve off"),
            "{}",
            solved.render_text()
        );
        assert_eq!(solved.to_json()["presolve_retried"], true);
        let solved = solve_model(&floor_edge(0.5), &opts, None);
        assert_eq!(solved.verdict, SolveVerdict::Infeasible, "{solved:?}");
        let d = solved.diagnostic.expect("a diagnostic");
        assert_eq!(d.code, codes::E0603_INFEASIBLE);
        assert!(d.message.contains("nor with presolve off"), "{}", d.message);
    }

    #[test]
    fn non_linear_models_are_refused() {
        for m in [qp_model(), cone_model()] {
            let d = solve(&m, &HighsOptions::default()).expect_err("not linear");
            assert_eq!(d.code, codes::E0460_HIGHS_NOT_LINEAR);
        }
    }

    #[test]
    fn options_are_passed_and_checked() {
        let m = knapsack();
        let opts = HighsOptions {
            time_limit: Some(30.0),
            mip_rel_gap: Some(0.0),
            seed: 7,
            ..HighsOptions::default()
        };
        let outcome = solve(&m, &opts).expect("solves");
        let expected = brute_force(&m).expect("feasible");
        assert!((optimal(&outcome) - expected).abs() < TOL);
        assert!(outcome.gap.is_some_and(|g| g <= TOL), "{outcome:?}");
        let bad = HighsOptions {
            time_limit: Some(-1.0),
            ..HighsOptions::default()
        };
        let d = solve(&m, &bad).expect_err("negative time limit");
        assert_eq!(d.code, codes::E0461_HIGHS_FAILED);
        assert!(d.message.contains("`time_limit`"), "{}", d.message);
    }

    fn temp_dir(test: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("mtlc-milp-io-{}-{test}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        dir
    }

    fn solve_written(dir: &std::path::Path, file: &str, text: &str) -> HighsOutcome {
        let path = dir.join(file);
        std::fs::write(&path, text).expect("write");
        solve_file(&path, &HighsOptions::default()).expect("HiGHS reads the file")
    }

    #[test]
    fn lp_and_mps_files_read_back_with_the_same_optimum() {
        let dir = temp_dir("milp");
        for m in [milp_model(), knapsack()] {
            let expected = optimal(&solve(&m, &HighsOptions::default()).expect("solves"));
            let from_lp = solve_written(&dir, "m.lp", &lp::to_lp(&m).expect("LP"));
            let from_mps = solve_written(&dir, "m.mps", &mps::to_mps(&m, "m").expect("MPS"));
            for (format, outcome) in [("lp", from_lp), ("mps", from_mps)] {
                let got = optimal(&outcome);
                assert!(
                    (got - expected).abs() < TOL,
                    "{format}: {got} vs {expected}"
                );
                let x = outcome.x.expect("solution");
                assert_eq!(x.len(), m.vars.len(), "{format}: every column read");
            }
        }
        std::fs::remove_dir_all(&dir).expect("clean up");
    }

    #[test]
    fn quadratic_objective_reads_back_in_both_formats() {
        // Stationary point of x² + xy + y² − 3x: 2x + y = 3, x + 2y = 0 (Cramer's rule).
        let det = 2.0 * 2.0 - 1.0;
        let (x, y) = ((3.0 * 2.0) / det, (-3.0) / det);
        let expected = x * x + x * y + y * y - 3.0 * x + 5.0;
        let m = qp_model();
        let dir = temp_dir("qp");
        let from_lp = solve_written(&dir, "q.lp", &lp::to_lp(&m).expect("LP"));
        let from_mps = solve_written(&dir, "q.mps", &mps::to_mps(&m, "q").expect("MPS"));
        for (format, outcome) in [("lp", from_lp), ("mps", from_mps)] {
            let got = optimal(&outcome);
            assert!(
                (got - expected).abs() < 1e-5,
                "{format}: {got} vs {expected}"
            );
        }
        std::fs::remove_dir_all(&dir).expect("clean up");
    }

    #[test]
    fn unreadable_file_is_a_diagnostic() {
        let dir = temp_dir("bad");
        let path = dir.join("broken.lp");
        std::fs::write(&path, "Minimize\n obj: x +\nSubject To\n c: <= \nEnd\n").expect("write");
        let d = solve_file(&path, &HighsOptions::default()).expect_err("unreadable");
        assert_eq!(d.code, codes::E0462_HIGHS_READ);
        let missing = dir.join("missing.mps");
        let d = solve_file(&missing, &HighsOptions::default()).expect_err("missing");
        assert_eq!(d.code, codes::E0462_HIGHS_READ);
        std::fs::remove_dir_all(&dir).expect("clean up");
    }
}
