//! The simplex against Clarabel on random LPs, and its warm starts against cold solves.

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

use std::time::{Duration, Instant};

use super::lu::Factor;
use super::{CLOCK_EVERY, Simplex};
use crate::milp::{LinExpr, Model, Role, RowOrigin, Sense, VarId, VarKind};
use crate::solve::clarabel::ClarabelRelaxation;
use crate::solve::fixtures::{RelayLike, relay_like};
use crate::solve::presolve::min_contribution;
use crate::solve::relaxation::{Proof, RelaxStatus, Relaxation};

fn origin() -> RowOrigin {
    RowOrigin {
        role: Role::Predicate,
        node: None,
        time: None,
    }
}

/// A row: its `(variable, coefficient)` terms, whether it may be an equality, its right side.
type RandomRow = (Vec<(usize, f64)>, bool, f64);

/// A random LP: `n` variables with mixed bounds, `m` rows with mixed senses, sparse entries.
#[derive(Clone, Debug)]
struct RandomLp {
    bounds: Vec<(f64, f64)>,
    cost: Vec<f64>,
    rows: Vec<RandomRow>,
}

fn random_lp() -> impl Strategy<Value = RandomLp> {
    (2usize..7, 1usize..7).prop_flat_map(|(n, m)| {
        let bound = prop_oneof![
            Just((0.0, 1.0)),
            Just((-2.0, 3.0)),
            Just((0.0, f64::INFINITY)),
            Just((f64::NEG_INFINITY, 4.0)),
            Just((1.0, 1.0)),
            Just((-5.0, 5.0)),
        ];
        let row = (
            proptest::collection::vec((0..n, -3i32..=3), 1..=n),
            any::<bool>(),
            -4i32..=6,
        )
            .prop_map(|(terms, eq, rhs)| {
                let mut t: Vec<(usize, f64)> = Vec::new();
                for (j, c) in terms {
                    if c != 0 && !t.iter().any(|&(k, _)| k == j) {
                        t.push((j, f64::from(c)));
                    }
                }
                (t, eq, f64::from(rhs))
            });
        (
            proptest::collection::vec(bound, n),
            proptest::collection::vec(-3i32..=3, n),
            proptest::collection::vec(row, m),
        )
            .prop_map(|(bounds, cost, rows)| RandomLp {
                bounds,
                cost: cost.into_iter().map(f64::from).collect(),
                rows,
            })
    })
}

fn build(lp: &RandomLp, box_all: bool) -> Model {
    let mut model = Model::new();
    let vars: Vec<VarId> = lp
        .bounds
        .iter()
        .enumerate()
        .map(|(j, &(lo, hi))| {
            let (lo, hi) = if box_all {
                (lo.max(-50.0), hi.min(50.0))
            } else {
                (lo, hi)
            };
            model.add_var(format!("x{j}"), VarKind::Continuous, lo, hi)
        })
        .collect();
    for (i, (terms, eq, rhs)) in lp.rows.iter().enumerate() {
        let expr = LinExpr::from_terms(terms.iter().map(|&(j, c)| (vars[j], c)), 0.0);
        let sense = if *eq && i % 2 == 0 {
            Sense::Eq
        } else {
            Sense::Le
        };
        model.add_row(format!("r{i}"), origin(), expr, sense, *rhs);
    }
    model.objective.linear =
        LinExpr::from_terms(lp.cost.iter().enumerate().map(|(j, &c)| (vars[j], c)), 0.5);
    model
}

fn bounds(model: &Model) -> (Vec<f64>, Vec<f64>) {
    (
        model.vars.iter().map(|v| v.lo).collect(),
        model.vars.iter().map(|v| v.hi).collect(),
    )
}

#[test]
fn random_lps_agree_with_clarabel() {
    let mut runner = TestRunner::new(Config {
        cases: 300,
        ..Config::default()
    });
    runner
        .run(&random_lp(), |lp| {
            // Clarabel cannot certify unboundedness reliably with free variables, so the
            // comparison boxes every variable; unbounded models are tested separately.
            let model = build(&lp, true);
            let (lo, hi) = bounds(&model);
            let mut sx = Simplex::new(&model).expect("linear");
            let a = sx.solve(&lo, &hi);
            let mut cl = ClarabelRelaxation::new(&model, 1e-9, 200).expect("clarabel");
            let b = cl.solve(&lo, &hi);
            match (&a.status, &b.status) {
                (RelaxStatus::Optimal, RelaxStatus::Optimal) => {
                    prop_assert!(
                        (a.objective - b.objective).abs() <= 1e-5 * (1.0 + b.objective.abs()),
                        "simplex {} vs clarabel {}",
                        a.objective,
                        b.objective
                    );
                    for row in &model.rows {
                        let v = row.expr.eval(&a.x);
                        match row.sense {
                            Sense::Le => prop_assert!(v <= row.rhs + 1e-6),
                            Sense::Eq => prop_assert!((v - row.rhs).abs() <= 1e-6),
                        }
                    }
                }
                (RelaxStatus::Infeasible, RelaxStatus::Infeasible) => {}
                (x, y) => prop_assert!(false, "simplex {x:?} vs clarabel {y:?}"),
            }
            Ok(())
        })
        .expect("agreement");
}

#[test]
fn unbounded_lp_is_reported() {
    let mut model = Model::new();
    let x = model.add_var("x", VarKind::Continuous, 0.0, f64::INFINITY);
    let y = model.add_var("y", VarKind::Continuous, f64::NEG_INFINITY, f64::INFINITY);
    model.add_row(
        "r",
        origin(),
        LinExpr::from_terms([(x, 1.0), (y, -1.0)], 0.0),
        Sense::Le,
        1.0,
    );
    model.objective.linear = LinExpr::from_terms([(x, -1.0)], 0.0);
    let (lo, hi) = bounds(&model);
    let out = Simplex::new(&model).expect("linear").solve(&lo, &hi);
    assert_eq!(out.status, RelaxStatus::Unbounded);
}

#[test]
fn free_variables_with_costs_are_cleaned_up_by_the_primal_phase() {
    // min x - y  s.t.  x - y >= -1 (i.e. -x + y <= 1), x, y free, x + y = 0: optimum -1.
    let mut model = Model::new();
    let x = model.add_var("x", VarKind::Continuous, f64::NEG_INFINITY, f64::INFINITY);
    let y = model.add_var("y", VarKind::Continuous, f64::NEG_INFINITY, f64::INFINITY);
    model.add_row(
        "a",
        origin(),
        LinExpr::from_terms([(x, -1.0), (y, 1.0)], 0.0),
        Sense::Le,
        1.0,
    );
    model.add_row(
        "b",
        origin(),
        LinExpr::from_terms([(x, 1.0), (y, 1.0)], 0.0),
        Sense::Eq,
        0.0,
    );
    model.objective.linear = LinExpr::from_terms([(x, 1.0), (y, -1.0)], 0.0);
    let (lo, hi) = bounds(&model);
    let out = Simplex::new(&model).expect("linear").solve(&lo, &hi);
    assert_eq!(out.status, RelaxStatus::Optimal);
    assert!((out.objective + 1.0).abs() < 1e-9, "{}", out.objective);
}

/// `steps` node bounds of a deterministic walk from `seed`: each fixes one of `binaries` at 0
/// or 1, after returning to the root bounds `lo`, `hi` one step in four on average.
fn fixing_walk(
    lo: &[f64],
    hi: &[f64],
    binaries: &[usize],
    seed: u64,
    steps: usize,
) -> Vec<(Vec<f64>, Vec<f64>)> {
    let mut state = seed;
    let (mut l, mut h) = (lo.to_vec(), hi.to_vec());
    (0..steps)
        .map(|_| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let j = binaries[(state >> 33) as usize % binaries.len()];
            let v = ((state >> 20) & 1) as f64;
            if (state >> 40) % 4 == 0 {
                l = lo.to_vec();
                h = hi.to_vec();
            }
            l[j] = v;
            h[j] = v;
            (l.clone(), h.clone())
        })
        .collect()
}

#[test]
fn warm_solves_match_cold_solves_on_the_relay_model() {
    let (model, lo, hi, binaries) = linear_relay(10);
    let mut warm = Simplex::new(&model).expect("linear");
    let root = warm.solve(&lo, &hi);
    assert_eq!(root.status, RelaxStatus::Optimal);
    let mut warm_iterations = 0;
    let mut cold_iterations = 0;
    for (l, h) in fixing_walk(&lo, &hi, &binaries, 12345, 60) {
        let a = warm.solve(&l, &h);
        let b = Simplex::new(&model).expect("linear").solve(&l, &h);
        warm_iterations += a.iterations;
        cold_iterations += b.iterations;
        assert_eq!(a.status, b.status);
        if a.status == RelaxStatus::Optimal {
            assert!(
                (a.objective - b.objective).abs() <= 1e-6 * (1.0 + b.objective.abs()),
                "warm {} cold {}",
                a.objective,
                b.objective
            );
        }
    }
    assert!(
        warm_iterations < cold_iterations,
        "warm {warm_iterations} cold {cold_iterations}"
    );
}

#[test]
fn factor_solves_agree_with_the_matrix() {
    // A 5×5 basis mixing singletons and a dense 3×3 nucleus, then three Forrest–Tomlin updates.
    let cols: Vec<Vec<(usize, f64)>> = vec![
        vec![(0, 2.0), (3, 1.0)],
        vec![(1, 1.0), (2, 4.0), (4, -1.0)],
        vec![(1, 3.0), (2, 1.0), (4, 2.0)],
        vec![(3, -1.0)],
        vec![(1, 1.0), (2, 1.0), (4, 5.0)],
    ];
    let dense = |cols: &[Vec<(usize, f64)>]| {
        let mut b = vec![vec![0.0; 5]; 5];
        for (p, c) in cols.iter().enumerate() {
            for &(i, v) in c {
                b[i][p] = v;
            }
        }
        b
    };
    let mut f = Factor::new(5, &cols).expect("nonsingular");
    let mut cur = cols.clone();
    let mut work = Vec::new();
    for step in 0..3 {
        let b = dense(&cur);
        let rhs = [1.0, -2.0, 0.5, 3.0, 1.5];
        let mut x = rhs.to_vec();
        f.ftran(&mut x, &mut work);
        for i in 0..5 {
            let v: f64 = (0..5).map(|p| b[i][p] * x[p]).sum();
            assert!((v - rhs[i]).abs() < 1e-10, "ftran row {i} step {step}");
        }
        let mut y = rhs.to_vec();
        f.btran(&mut y, &mut work);
        for p in 0..5 {
            let v: f64 = (0..5).map(|i| b[i][p] * y[i]).sum();
            assert!((v - rhs[p]).abs() < 1e-10, "btran pos {p} step {step}");
        }
        // Replace position `step` by a new column.
        let new = vec![(step, 1.5), ((step + 2) % 5, -0.5)];
        let mut alpha = vec![0.0; 5];
        for &(i, v) in &new {
            alpha[i] = v;
        }
        let mut spike = Vec::new();
        f.ftran_spike(&mut alpha, &mut work, &mut spike);
        f.update(step, alpha[step], &spike).expect("stable update");
        cur[step] = new;
    }
    assert!(Factor::new(2, &[vec![(0, 1.0)], vec![(0, 2.0)]]).is_err());
}

/// Dense `B x` for a basis given by columns.
fn times(cols: &[Vec<(usize, f64)>], x: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; cols.len()];
    for (p, c) in cols.iter().enumerate() {
        for &(i, v) in c {
            out[i] += v * x[p];
        }
    }
    out
}

#[test]
fn forrest_tomlin_updates_agree_with_the_matrix() {
    // Random sparse 14×14 bases (a slack diagonal plus random entries), 60 column
    // replacements each, some at the same position twice in a row: after every update ftran
    // and btran solve the current matrix, and an update the factor calls unstable is followed
    // by a fresh factorisation.
    let m = 14;
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let mut rebuilt = 0;
    for _ in 0..20 {
        let mut cols: Vec<Vec<(usize, f64)>> = (0..m).map(|p| vec![(p, 1.0)]).collect();
        let mut f = Factor::new(m, &cols).expect("identity");
        for update in 0..60 {
            let p = if update % 7 == 3 {
                (next() % m as u64) as usize
            } else {
                update % m
            };
            let mut col: Vec<(usize, f64)> = Vec::new();
            for _ in 0..1 + next() % 4 {
                let i = (next() % m as u64) as usize;
                let v = (next() % 2000) as f64 / 500.0 - 2.0;
                if v != 0.0 && !col.iter().any(|&(r, _)| r == i) {
                    col.push((i, v));
                }
            }
            let mut alpha = vec![0.0; m];
            for &(i, v) in &col {
                alpha[i] = v;
            }
            let mut spike = Vec::new();
            let mut work = Vec::new();
            f.ftran_spike(&mut alpha, &mut work, &mut spike);
            if alpha[p].abs() < 1e-3 {
                continue;
            }
            cols[p] = col;
            if f.update(p, alpha[p], &spike).is_err() {
                rebuilt += 1;
                f = Factor::new(m, &cols).expect("the new column keeps the basis nonsingular");
            }
            let rhs: Vec<f64> = (0..m).map(|i| (i as f64 * 0.37).sin()).collect();
            let mut x = rhs.clone();
            f.ftran(&mut x, &mut work);
            let bx = times(&cols, &x);
            let scale = 1.0 + x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            for i in 0..m {
                assert!((bx[i] - rhs[i]).abs() < 1e-8 * scale, "ftran row {i}");
            }
            let mut y = rhs.clone();
            f.btran(&mut y, &mut work);
            let scale = 1.0 + y.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            for (p, c) in cols.iter().enumerate() {
                let v: f64 = c.iter().map(|&(i, a)| a * y[i]).sum();
                assert!((v - rhs[p]).abs() < 1e-8 * scale, "btran position {p}");
            }
        }
    }
    assert!(rebuilt < 60, "{rebuilt} of 1200 updates were unstable");
}

#[test]
fn an_update_whose_pivot_disagrees_is_unstable() {
    let cols: Vec<Vec<(usize, f64)>> = vec![vec![(0, 2.0), (1, 1.0)], vec![(1, 1.0)]];
    let mut f = Factor::new(2, &cols).expect("nonsingular");
    let mut alpha = vec![1.0, 0.5];
    let (mut spike, mut work) = (Vec::new(), Vec::new());
    f.ftran_spike(&mut alpha, &mut work, &mut spike);
    // The true pivot at position 0 is alpha[0]; claiming another one must be refused.
    assert!(f.update(0, alpha[0] * 3.0, &spike).is_err());
}

/// Strong branching trusts an iteration-limited solve's objective as a bound: it must never
/// exceed the optimum. A covering LP without costs makes every dual step degenerate, so the
/// dual simplex perturbs its costs after `DEGENERATE_STEPS` steps; a limit reached after that
/// once reported +∞ (which pruned feasible children in the tree).
#[test]
fn iteration_limited_solves_bound_the_optimum_from_below() {
    let (n, rows) = (150usize, 120usize);
    let mut model = Model::new();
    let vars: Vec<VarId> = (0..n)
        .map(|j| model.add_var(format!("x{j}"), VarKind::Continuous, 0.0, 1.0))
        .collect();
    let mut state = 42u64;
    let mut next = |k: usize| {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 33) as usize % k
    };
    for i in 0..rows {
        let terms: Vec<(VarId, f64)> = (0..3).map(|_| (vars[next(n)], -1.0)).collect();
        let expr = LinExpr::from_terms(terms, 0.0);
        model.add_row(format!("cover{i}"), origin(), expr, Sense::Le, -1.0);
    }
    let (lo, hi) = bounds(&model);
    let mut full = Simplex::new(&model).expect("linear");
    let truth = full.solve(&lo, &hi);
    assert_eq!(truth.status, RelaxStatus::Optimal);
    let mut limited = 0;
    for cap in (5..=200).step_by(5) {
        let r = Simplex::new(&model)
            .expect("linear")
            .solve_limited(&lo, &hi, cap);
        match r.status {
            RelaxStatus::IterationLimit => {
                limited += 1;
                assert!(
                    r.objective <= truth.objective + 1e-9,
                    "cap {cap}: bound {} above the optimum {}",
                    r.objective,
                    truth.objective
                );
            }
            RelaxStatus::Optimal => assert!((r.objective - truth.objective).abs() <= 1e-9),
            other => panic!("cap {cap}: {other:?}"),
        }
    }
    assert!(limited >= 8, "only {limited} limited solves");
}

/// Random bound fixings of the relay model's binaries, each solved warm with a cutoff half-way
/// between the root bound and the node's optimum (known from a cold solve): the solve may stop
/// early with `Cutoff` only with a bound above the cutoff and not above the optimum, and a
/// cutoff above the optimum gives the same answer as a full solve.
#[test]
fn cutoff_solves_stop_only_with_a_valid_bound_above_the_cutoff() {
    let (model, lo, hi, binaries) = linear_relay(10);
    let mut warm = Simplex::new(&model).expect("linear");
    let root = warm.solve(&lo, &hi).objective;
    let (mut stopped, mut saved) = (0, 0u64);
    for (l, h) in fixing_walk(&lo, &hi, &binaries, 777, 80) {
        let truth = Simplex::new(&model).expect("linear").solve(&l, &h);
        let from_root = || {
            let mut s = Simplex::new(&model).expect("linear");
            s.solve(&lo, &hi);
            s
        };
        let full = from_root().solve(&l, &h);
        let mut probe = from_root();
        if truth.status != RelaxStatus::Optimal {
            // An infeasible node's optimum (+∞) is above any cutoff.
            let r = warm.solve_with_cutoff(&l, &h, u64::MAX, root);
            assert_eq!(truth.status, RelaxStatus::Infeasible);
            match r.status {
                RelaxStatus::Infeasible => {}
                RelaxStatus::Cutoff => assert!(r.objective > root),
                other => panic!("infeasible node solved as {other:?}"),
            }
            continue;
        }
        let cutoff = 0.5 * (root + truth.objective);
        let r = probe.solve_with_cutoff(&l, &h, u64::MAX, cutoff);
        match r.status {
            RelaxStatus::Cutoff => {
                stopped += 1;
                saved += full.iterations.saturating_sub(r.iterations);
                assert!(r.objective > cutoff, "{} <= {cutoff}", r.objective);
                assert!(
                    r.objective <= truth.objective + 1e-6 * (1.0 + truth.objective.abs()),
                    "bound {} above the optimum {}",
                    r.objective,
                    truth.objective
                );
            }
            RelaxStatus::Optimal => {
                assert!((r.objective - truth.objective).abs() <= 1e-6 * (1.0 + root.abs()));
            }
            other => panic!("{other:?}"),
        }
        let above = warm.solve_with_cutoff(&l, &h, u64::MAX, truth.objective + 1.0);
        assert_eq!(above.status, RelaxStatus::Optimal);
        assert!((above.objective - truth.objective).abs() <= 1e-6 * (1.0 + root.abs()));
    }
    assert!(stopped >= 5, "only {stopped} solves stopped at the cutoff");
    assert!(saved > 0, "stopping at the cutoff saved no iterations");
}

/// A node restarted from its parent's saved basis carries the basis's steepest-edge weights:
/// over many restarts of the relay model it takes fewer pivots than the same restarts with
/// unit weights (what the engine did before), to the same optima.
#[test]
fn a_saved_basis_restarts_with_its_pricing_weights() {
    let model = relay_like(&RelayLike {
        steps: 20,
        max_speed: None,
        ..RelayLike::default()
    });
    let (lo, hi) = bounds(&model);
    let binaries: Vec<usize> = (0..model.vars.len())
        .filter(|&j| model.vars[j].kind == VarKind::Binary)
        .collect();
    let (mut kept, mut unit, mut compared) = (0, 0, 0);
    for (k, &j) in binaries.iter().enumerate().take(40) {
        let (mut pl, mut ph) = (lo.clone(), hi.clone());
        pl[j] = 1.0;
        ph[j] = 1.0;
        let (mut cl, mut ch) = (pl.clone(), ph.clone());
        for step in [3, 7, 11, 17] {
            let other = binaries[(k + step) % binaries.len()];
            let v = if step % 2 == 0 { 1.0 } else { 0.0 };
            cl[other] = v;
            ch[other] = v;
        }
        let mut parent = Simplex::new(&model).expect("linear");
        if parent.solve(&pl, &ph).status != RelaxStatus::Optimal {
            continue;
        }
        let saved = parent.basis();
        let restart = |basis: &super::Basis| {
            let mut s = Simplex::new(&model).expect("linear");
            s.set_basis(basis);
            s.solve(&cl, &ch)
        };
        let a = restart(&saved);
        let b = restart(&super::Basis(saved.0.clone(), vec![1.0; saved.1.len()]));
        assert_eq!(a.status, b.status);
        if a.status == RelaxStatus::Optimal {
            compared += 1;
            kept += a.iterations;
            unit += b.iterations;
            assert!((a.objective - b.objective).abs() <= 1e-6 * (1.0 + a.objective.abs()));
        }
    }
    assert!(compared >= 10, "only {compared} restarts compared");
    assert!(
        kept < unit,
        "saved weights {kept} pivots, unit weights {unit}"
    );
}

/// The linear relay model at `steps` steps, its root bounds and binaries.
fn linear_relay(steps: usize) -> (Model, Vec<f64>, Vec<f64>, Vec<usize>) {
    let model = relay_like(&RelayLike {
        steps,
        max_speed: None,
        ..RelayLike::default()
    });
    let (lo, hi) = bounds(&model);
    let binaries = (0..model.vars.len())
        .filter(|&j| model.vars[j].kind == VarKind::Binary)
        .collect();
    (model, lo, hi, binaries)
}

#[test]
fn a_past_deadline_stops_the_simplex_and_leaves_its_basis_usable() {
    let (model, lo, hi, binaries) = linear_relay(20);
    let truth = Simplex::new(&model).expect("linear").solve(&lo, &hi);
    assert_eq!(truth.status, RelaxStatus::Optimal);
    assert!(
        truth.iterations > CLOCK_EVERY,
        "the cold solve takes {} iterations: too few to show the stop",
        truth.iterations
    );
    let mut s = Simplex::new(&model).expect("linear");
    s.set_deadline(Some(Instant::now()));
    let stopped = s.solve(&lo, &hi);
    assert_eq!(stopped.status, RelaxStatus::TimeLimit);
    assert!(stopped.iterations <= CLOCK_EVERY, "{}", stopped.iterations);
    assert_eq!(
        stopped.objective,
        f64::NEG_INFINITY,
        "a stopped solve is no bound"
    );
    let limited = s.solve_limited(&lo, &hi, 25);
    assert_eq!(
        limited.status,
        RelaxStatus::TimeLimit,
        "strong branching stops too"
    );
    let cut = s.solve_with_cutoff(&lo, &hi, u64::MAX, truth.objective - 1.0);
    assert_eq!(
        (cut.status, cut.objective),
        (RelaxStatus::TimeLimit, f64::NEG_INFINITY),
        "a node solve with a cutoff stops too, and proves no bound"
    );
    s.set_deadline(None);
    let root = s.solve(&lo, &hi);
    assert_eq!(root.status, RelaxStatus::Optimal);
    assert!((root.objective - truth.objective).abs() <= 1e-9 * (1.0 + truth.objective.abs()));
    // From an optimal basis (the search's warm start), a child stopped by the deadline leaves
    // a basis from which the same child is then solved exactly.
    let (mut l, h) = (lo.clone(), hi.clone());
    for &j in binaries.iter().step_by(3) {
        l[j] = 1.0;
    }
    s.set_deadline(Some(Instant::now()));
    assert_eq!(s.solve(&l, &h).status, RelaxStatus::TimeLimit);
    s.set_deadline(None);
    let child = s.solve(&l, &h);
    let cold = Simplex::new(&model).expect("linear").solve(&l, &h);
    assert_eq!(child.status, cold.status);
    if cold.status == RelaxStatus::Optimal {
        assert!((child.objective - cold.objective).abs() <= 1e-6 * (1.0 + cold.objective.abs()));
    }
}

#[test]
fn a_deadline_that_does_not_bind_changes_no_solve() {
    let (model, lo, hi, binaries) = linear_relay(12);
    let mut plain = Simplex::new(&model).expect("linear");
    let mut timed = Simplex::new(&model).expect("linear");
    timed.set_deadline(Some(Instant::now() + Duration::from_secs(3600)));
    let root = Simplex::new(&model)
        .expect("linear")
        .solve(&lo, &hi)
        .objective;
    let cutoff = root + 1e-3 * (1.0 + root.abs());
    let mut cut = 0;
    let mut state = 99u64;
    let (mut l, mut h) = (lo.clone(), hi.clone());
    for k in 0..40 {
        if k > 0 {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let j = binaries[(state >> 33) as usize % binaries.len()];
            let v = ((state >> 20) & 1) as f64;
            l[j] = v;
            h[j] = v;
        }
        let a = plain.solve(&l, &h);
        let b = timed.solve(&l, &h);
        assert_eq!(a, b, "solve {k}");
        let a = plain.solve_limited(&lo, &hi, 25);
        let b = timed.solve_limited(&lo, &hi, 25);
        assert_eq!(a, b, "limited solve {k}");
        // A cutoff just above the root bound stops some of these node solves early.
        let a = plain.solve_with_cutoff(&l, &h, u64::MAX, cutoff);
        let b = timed.solve_with_cutoff(&l, &h, u64::MAX, cutoff);
        assert_eq!(a, b, "cutoff solve {k}");
        cut += usize::from(a.status == RelaxStatus::Cutoff);
    }
    assert!(cut >= 3, "only {cut} solves stopped at the cutoff");
    assert_eq!(plain.stats(), timed.stats());
}

/// The largest value of the proof's left side over the points of `model` (its rows and its own
/// bounds) with objective at most `cutoff`, by a cold solve of a second simplex; `None` when
/// there is no such point.
fn proof_maximum(model: &Model, proof: &Proof, cutoff: Option<f64>) -> Option<f64> {
    let mut m = model.clone();
    if let Some(c) = cutoff {
        let objective = m.objective.linear.clone();
        m.add_row("cutoff", origin(), objective, Sense::Le, c);
    }
    m.objective.linear =
        LinExpr::from_terms(proof.terms.iter().map(|&(j, a)| (VarId(j as u32), -a)), 0.0);
    let (lo, hi) = bounds(&m);
    let out = Simplex::new(&m).expect("linear").solve(&lo, &hi);
    match out.status {
        RelaxStatus::Optimal => Some(-out.objective),
        RelaxStatus::Infeasible => None,
        other => panic!("proof maximisation: {other:?}"),
    }
}

/// The smallest value of the proof's left side over the box `lo`, `hi`.
fn proof_minimum(proof: &Proof, lo: &[f64], hi: &[f64]) -> f64 {
    proof
        .terms
        .iter()
        .map(|&(j, a)| min_contribution(a, lo[j], hi[j]))
        .sum()
}

/// Farkas proofs of infeasible random LPs (half of the bounded variables fixed at a bound):
/// every one is violated by the bounds of its solve and satisfied by every point of the rows
/// within the model's own bounds.
#[test]
fn farkas_proofs_of_infeasible_solves_are_valid_and_violated() {
    let mut runner = TestRunner::new(Config {
        cases: 300,
        ..Config::default()
    });
    let proved = std::cell::Cell::new(0);
    runner
        .run(&random_lp(), |lp| {
            let model = build(&lp, true);
            let (mut lo, mut hi) = bounds(&model);
            for j in (0..lo.len()).step_by(2) {
                if j % 4 == 0 {
                    hi[j] = lo[j];
                } else {
                    lo[j] = hi[j];
                }
            }
            let mut sx = Simplex::new(&model).expect("linear");
            let out = sx.solve(&lo, &hi);
            let proof = sx.proof();
            if out.status != RelaxStatus::Infeasible {
                if out.status == RelaxStatus::Optimal {
                    prop_assert!(
                        proof.is_none(),
                        "an optimal solve without cutoff proved {proof:?}"
                    );
                }
                return Ok(());
            }
            let Some(proof) = proof else {
                return Ok(());
            };
            proved.set(proved.get() + 1);
            let min = proof_minimum(&proof, &lo, &hi);
            prop_assert!(min > proof.rhs, "not violated: {min} <= {}", proof.rhs);
            if let Some(max) = proof_maximum(&model, &proof, None) {
                prop_assert!(
                    max <= proof.rhs + 1e-7 * (1.0 + proof.rhs.abs()),
                    "invalid: {max} > {}",
                    proof.rhs
                );
            }
            Ok(())
        })
        .expect("valid proofs");
    let proved = proved.get();
    assert!(proved >= 30, "only {proved} infeasible solves had a proof");
}

/// Proofs of solves stopped at (or optimal above) a cutoff on the relay model: violated by the
/// node's bounds, and satisfied by every point of the rows with objective at most the cutoff.
#[test]
fn cutoff_proofs_are_valid_and_violated() {
    let (model, lo, hi, binaries) = linear_relay(10);
    let mut sx = Simplex::new(&model).expect("linear");
    let root = sx.solve(&lo, &hi).objective;
    let mut proved = 0;
    for (l, h) in fixing_walk(&lo, &hi, &binaries, 4242, 120) {
        let cutoff = root + 0.02 * (1.0 + root.abs());
        let out = sx.solve_with_cutoff(&l, &h, u64::MAX, cutoff);
        let proof = sx.proof();
        match out.status {
            RelaxStatus::Cutoff => {}
            RelaxStatus::Optimal if out.objective > cutoff => {}
            RelaxStatus::Optimal => {
                assert!(proof.is_none(), "a solve below its cutoff proved {proof:?}");
                continue;
            }
            _ => continue,
        }
        let proof = proof.expect("a solve above its cutoff has a proof");
        proved += 1;
        let min = proof_minimum(&proof, &l, &h);
        assert!(min > proof.rhs, "not violated: {min} <= {}", proof.rhs);
        if let Some(max) = proof_maximum(&model, &proof, Some(cutoff)) {
            assert!(
                max <= proof.rhs + 1e-6 * (1.0 + proof.rhs.abs()),
                "invalid: {max} > {}",
                proof.rhs
            );
        }
    }
    assert!(proved >= 10, "only {proved} solves above the cutoff");
}
