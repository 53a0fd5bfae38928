//! Branch-and-bound against brute-force enumeration, and per-class cases.

use mtlc::milp::{LinExpr, Model, Role, RowOrigin, Sense, VarId, VarKind};
use mtlc::solve::clarabel::ClarabelRelaxation;
use mtlc::solve::fixtures::{RelayLike, relay_like};
use mtlc::solve::heuristics::{is_feasible, objective_value};
use mtlc::solve::relaxation::{RelaxStatus, Relaxation};
use mtlc::solve::{Branching, NodeSelection, Settings, Status, solve};

/// xorshift64*: a seeded, dependency-free generator.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    fn int(&mut self, lo: i64, hi: i64) -> i64 {
        lo + (self.next() % ((hi - lo + 1) as u64)) as i64
    }
}

fn origin() -> RowOrigin {
    RowOrigin {
        role: Role::Predicate,
        node: None,
        time: None,
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    PureBinary,
    Milp,
    Misocp,
}

/// A random instance: `nb` binaries, a few bounded continuous variables, random rows whose
/// right-hand sides come from random reference points (so some instances are infeasible).
fn random_model(rng: &mut Rng, kind: Kind, nb: usize) -> Model {
    let mut m = Model::new();
    let z: Vec<VarId> = (0..nb)
        .map(|i| m.add_var(format!("z{i}"), VarKind::Binary, 0.0, 1.0))
        .collect();
    let nc = if kind == Kind::PureBinary {
        0
    } else {
        2 + rng.int(0, 1) as usize
    };
    let x: Vec<VarId> = (0..nc)
        .map(|i| m.add_var(format!("x{i}"), VarKind::Continuous, -5.0, 5.0))
        .collect();
    let n_rows = 1 + rng.int(0, (nb / 2 + 2) as i64) as usize;
    for r in 0..n_rows {
        let mut terms = Vec::new();
        let mut at_ref = 0.0;
        for &v in &z {
            if rng.unit() < 0.6 {
                let c = rng.int(-5, 5) as f64;
                terms.push((v, c));
                at_ref += c * rng.int(0, 1) as f64;
            }
        }
        for &v in &x {
            if rng.unit() < 0.7 {
                let c = rng.int(-3, 3) as f64;
                terms.push((v, c));
                at_ref += c * rng.range(-5.0, 5.0);
            }
        }
        let eq = kind != Kind::PureBinary && r == 0 && rng.unit() < 0.3;
        let expr = LinExpr::from_terms(terms, 0.0);
        if eq {
            let cont: Vec<(VarId, f64)> = expr
                .terms()
                .iter()
                .filter(|(v, _)| x.contains(v))
                .copied()
                .collect();
            if !cont.is_empty() {
                let e = LinExpr::from_terms(cont, 0.0);
                m.add_row(
                    format!("r{r}"),
                    origin(),
                    e,
                    Sense::Eq,
                    rng.range(-2.0, 2.0),
                );
                continue;
            }
        }
        let rhs = (at_ref + rng.range(-1.0, 3.0)).round();
        m.add_row(format!("r{r}"), origin(), expr, Sense::Le, rhs);
    }
    let mut linear = LinExpr::new();
    for &v in z.iter().chain(&x) {
        linear.add_term(v, rng.int(-10, 10) as f64);
    }
    m.objective.linear = linear;
    if kind != Kind::PureBinary && rng.unit() < 0.5 {
        for &v in &x {
            m.objective.quadratic.push((v, v, rng.range(0.1, 2.0)));
        }
    }
    if kind == Kind::Misocp {
        let t = m.add_var("t", VarKind::Continuous, 0.0, 50.0);
        let xs = vec![
            LinExpr::from_terms([(x[0], 1.0), (z[0], -2.0)], 1.0),
            LinExpr::from_terms([(x[1], 1.0), (z[nb - 1], 1.5)], -0.5),
        ];
        m.add_cone("dist", origin(), LinExpr::term(t, 1.0), xs);
        m.objective.linear.add_term(t, rng.range(1.0, 5.0));
        let radius = LinExpr::from_terms([(z[nb / 2], 3.0)], 1.5);
        let xs = x.iter().map(|&v| LinExpr::term(v, 1.0)).collect();
        m.add_cone("ball", origin(), radius, xs);
    }
    m
}

/// The continuous model left when the binaries take the values `bits`.
fn fix_binaries(m: &Model, bits: u32) -> (Model, Vec<Option<usize>>) {
    let mut out = Model::new();
    let mut map = vec![None; m.vars.len()];
    let mut value = vec![0.0; m.vars.len()];
    let mut b = 0;
    for (j, v) in m.vars.iter().enumerate() {
        if v.kind == VarKind::Binary {
            value[j] = f64::from((bits >> b) & 1);
            b += 1;
        } else {
            map[j] = Some(out.vars.len());
            out.add_var(v.name.clone(), v.kind, v.lo, v.hi);
        }
    }
    let sub = |e: &LinExpr| {
        let mut c = e.constant_part();
        let mut terms = Vec::new();
        for (v, a) in e.terms() {
            match map[v.index()] {
                Some(i) => terms.push((VarId(i as u32), *a)),
                None => c += a * value[v.index()],
            }
        }
        LinExpr::from_terms(terms, c)
    };
    for r in &m.rows {
        let e = sub(&r.expr);
        let rhs = r.rhs - e.constant_part();
        let e = LinExpr::from_terms(e.terms().to_vec(), 0.0);
        out.add_row(r.name.clone(), r.origin.clone(), e, r.sense, rhs);
    }
    for c in &m.cones {
        let xs = c.xs.iter().map(sub).collect();
        out.add_cone(c.name.clone(), c.origin.clone(), sub(&c.t), xs);
    }
    out.objective.linear = sub(&m.objective.linear);
    for &(a, bb, q) in &m.objective.quadratic {
        let (Some(i), Some(k)) = (map[a.index()], map[bb.index()]) else {
            panic!("quadratic terms are on continuous variables only");
        };
        out.objective
            .quadratic
            .push((VarId(i as u32), VarId(k as u32), q));
    }
    (out, map)
}

/// Best objective over all binary assignments (`None`: infeasible).
fn brute_force(m: &Model) -> Option<f64> {
    let nb = m.n_binaries();
    let mut best: Option<f64> = None;
    for bits in 0..(1u32 << nb) {
        let (cont, _) = fix_binaries(m, bits);
        let value = if cont.vars.is_empty() {
            let rows_ok = cont.rows.iter().all(|r| match r.sense {
                Sense::Le => 0.0 <= r.rhs + 1e-9,
                Sense::Eq => r.rhs.abs() <= 1e-9,
            });
            rows_ok.then(|| cont.objective.linear.constant_part())
        } else {
            let mut relax = ClarabelRelaxation::new(&cont, 1e-9, 200).expect("relaxation");
            let lo: Vec<f64> = cont.vars.iter().map(|v| v.lo).collect();
            let hi: Vec<f64> = cont.vars.iter().map(|v| v.hi).collect();
            let out = relax.solve(&lo, &hi);
            match out.status {
                RelaxStatus::Optimal => Some(out.objective),
                RelaxStatus::Infeasible => None,
                other => panic!("brute force relaxation: {other:?}"),
            }
        };
        if let Some(v) = value {
            best = Some(best.map_or(v, |b: f64| b.min(v)));
        }
    }
    best
}

fn exact() -> Settings {
    Settings {
        abs_gap: 1e-8,
        rel_gap: 1e-8,
        ..Settings::default()
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-6 * b.abs().max(1.0)
}

#[test]
fn matches_brute_force_on_random_instances() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let (mut feasible, mut infeasible) = (0, 0);
    let kinds = [Kind::PureBinary, Kind::Milp, Kind::Misocp];
    for i in 0..240 {
        let kind = kinds[i % 3];
        let nb = match (i % 40 == 39, kind == Kind::PureBinary || i == 119) {
            (true, true) => 12,
            (true, false) => 10,
            (false, _) => 2 + (i / 3) % 7,
        };
        let m = random_model(&mut rng, kind, nb);
        let branching = if i % 2 == 0 {
            Branching::PseudoCost
        } else {
            Branching::MostFractional
        };
        let settings = Settings {
            branching,
            ..exact()
        };
        let out = solve(&m, &settings, None);
        match brute_force(&m) {
            Some(best) => {
                feasible += 1;
                assert_eq!(
                    out.status,
                    Status::Optimal,
                    "instance {i} ({kind:?}, {nb} binaries)"
                );
                assert!(
                    close(out.objective, best),
                    "instance {i} ({kind:?}): {} vs brute force {best}",
                    out.objective
                );
                let x = out.x.as_deref().expect("optimal comes with a point");
                assert!(is_feasible(&m, x, 1e-6), "instance {i}: point infeasible");
            }
            None => {
                infeasible += 1;
                assert_eq!(out.status, Status::Infeasible, "instance {i} ({kind:?})");
            }
        }
    }
    assert!(feasible >= 100, "{feasible} feasible instances");
    assert!(infeasible >= 10, "{infeasible} infeasible instances");
}

/// With a loose gap the search prunes nodes whose bound is within the gap of the incumbent;
/// the bound it reports is the smallest of those, never the incumbent's objective, so it stays
/// at most the optimum even when the incumbent is not optimal.
#[test]
fn a_loose_gap_reports_a_bound_at_most_the_optimum() {
    let mut rng = Rng(0x5DEE_CE66_D1CE_5EED);
    let loose = Settings {
        abs_gap: 0.0,
        rel_gap: 0.25,
        lns: false,
        ..Settings::default()
    };
    let (mut checked, mut suboptimal) = (0, 0);
    for i in 0..90 {
        let kind = [Kind::PureBinary, Kind::Milp][i % 2];
        let m = random_model(&mut rng, kind, 4 + i % 7);
        let Some(best) = brute_force(&m) else {
            continue;
        };
        let out = solve(&m, &loose, None);
        assert_eq!(out.status, Status::Optimal, "instance {i}: {out}");
        let slack = 1e-6 * best.abs().max(1.0);
        assert!(
            out.bound <= best + slack,
            "instance {i}: bound {} above the optimum {best}",
            out.bound
        );
        assert!(out.objective >= best - slack, "instance {i}");
        assert!(
            out.objective - out.bound <= 0.25 * out.objective.abs() + slack,
            "instance {i}: gap {} beyond the tolerance",
            out.gap
        );
        checked += 1;
        suboptimal += usize::from(out.objective > best + slack);
    }
    assert!(checked >= 40, "{checked} feasible instances");
    assert!(
        suboptimal >= 3,
        "only {suboptimal} instances stopped above the optimum"
    );
}

/// max 5a + 4b + 3c s.t. 2a + 3b + c ≤ 5, 4a + b + 2c ≤ 11, 3a + 4b + 2c ≤ 8 (binaries): the
/// best binaries are a = b = 1, c = 0 (value 9; a, c gives 8, b, c gives 7, all three break the
/// first row); a continuous y ≤ 0.5 + a adds 1.5.
#[test]
fn known_milp_optimum() {
    let mut m = Model::new();
    let a = m.add_var("a", VarKind::Binary, 0.0, 1.0);
    let b = m.add_var("b", VarKind::Binary, 0.0, 1.0);
    let c = m.add_var("c", VarKind::Binary, 0.0, 1.0);
    let y = m.add_var("y", VarKind::Continuous, 0.0, 1.5);
    for (coef, rhs) in [
        ([2.0, 3.0, 1.0], 5.0),
        ([4.0, 1.0, 2.0], 11.0),
        ([3.0, 4.0, 2.0], 8.0),
    ] {
        let e = LinExpr::from_terms([(a, coef[0]), (b, coef[1]), (c, coef[2])], 0.0);
        m.add_row("cap", origin(), e, Sense::Le, rhs);
    }
    let e = LinExpr::from_terms([(y, 1.0), (a, -1.0)], 0.0);
    m.add_row("link", origin(), e, Sense::Le, 0.5);
    m.objective.linear = LinExpr::from_terms([(a, -5.0), (b, -4.0), (c, -3.0), (y, -1.0)], 0.0);
    let out = solve(&m, &exact(), None);
    assert_eq!(out.status, Status::Optimal);
    assert!(close(out.objective, -10.5), "{}", out.objective);
    let x = out.x.expect("point");
    assert_eq!([x[0], x[1], x[2]], [1.0, 1.0, 0.0]);
}

#[test]
fn infeasible_parity() {
    // z0 + z1 = 1 and z0 + z1 ≥ 1.5 have no binary solution; the relaxation alone is feasible.
    let mut m = Model::new();
    let z0 = m.add_var("z0", VarKind::Binary, 0.0, 1.0);
    let z1 = m.add_var("z1", VarKind::Binary, 0.0, 1.0);
    let z2 = m.add_var("z2", VarKind::Binary, 0.0, 1.0);
    let e = LinExpr::from_terms([(z0, 2.0), (z1, 2.0), (z2, 2.0)], 0.0);
    m.add_row("odd", origin(), e.clone(), Sense::Le, 3.0);
    let mut neg = LinExpr::new();
    neg.add_scaled(&e, -1.0);
    m.add_row("odd2", origin(), neg, Sense::Le, -3.0);
    let out = solve(&m, &exact(), None);
    assert_eq!(out.status, Status::Infeasible);
    assert!(out.x.is_none());
    assert!(out.diagnostic().is_some_and(|d| d.code.as_str() == "E0603"));
}

fn relay(steps: usize) -> Model {
    relay_like(&RelayLike {
        steps,
        ..RelayLike::default()
    })
}

#[test]
fn relay_like_is_solved_and_feasible() {
    let m = relay(8);
    let out = solve(&m, &Settings::default(), None);
    assert_eq!(out.status, Status::Optimal, "{out}");
    let x = out.x.as_deref().expect("point");
    assert!(is_feasible(&m, x, 1e-6));
    assert!(close(objective_value(&m, x), out.objective));
    assert!(out.objective > 0.0, "the regions are away from the start");
}

#[test]
fn node_limit_with_and_without_incumbent() {
    let m = relay(8);
    let without = Settings {
        node_limit: 1,
        presolve: false,
        node_selection: NodeSelection::BestBound,
        ..Settings::default()
    };
    let out = solve(&m, &without, None);
    assert_eq!(out.nodes, 1);
    assert!(
        matches!(out.status, Status::NodeLimit { .. }),
        "{}",
        out.status
    );
    let full = solve(&m, &Settings::default(), None);
    let start = full.x.expect("point");
    let out = solve(&m, &without, Some(&start));
    assert_eq!(out.status, Status::NodeLimit { incumbent: true });
    assert!(out.objective <= full.objective + 1e-6);
    let never = Settings {
        node_limit: 0,
        ..without
    };
    let out = solve(&m, &never, None);
    assert_eq!(out.status, Status::NodeLimit { incumbent: false });
    assert!(out.diagnostic().is_some_and(|d| d.code.as_str() == "E0606"));
}

#[test]
fn time_limit_without_incumbent() {
    let s = Settings {
        time_limit: Some(std::time::Duration::ZERO),
        ..Settings::default()
    };
    let out = solve(&relay(8), &s, None);
    assert_eq!(out.status, Status::TimeLimit { incumbent: false });
    assert_eq!(out.nodes, 0);
    assert!(out.x.is_none());
}

#[test]
fn deterministic() {
    let m = relay(8);
    for branching in [Branching::MostFractional, Branching::PseudoCost] {
        let s = Settings {
            branching,
            ..Settings::default()
        };
        let a = solve(&m, &s, None);
        let b = solve(&m, &s, None);
        assert_eq!(a.nodes, b.nodes);
        assert_eq!(a.x, b.x);
        assert_eq!(a.status, b.status);
    }
}

#[test]
fn malformed_model_is_invalid_not_a_panic() {
    let mut m = Model::new();
    let x = m.add_var("x", VarKind::Continuous, 0.0, 1.0);
    m.add_row(
        "bad",
        origin(),
        LinExpr::term(VarId(7), 1.0),
        Sense::Le,
        1.0,
    );
    m.objective.linear = LinExpr::term(x, f64::NAN);
    let out = solve(&m, &Settings::default(), None);
    assert!(
        matches!(out.status, Status::Invalid { .. }),
        "{}",
        out.status
    );
    assert!(out.diagnostic().is_some_and(|d| d.code.as_str() == "E0602"));
}

/// The observer of `solve_observed` (the CLI's live display) sees every progress entry of the
/// main search as it is recorded, in order, and does not change the result.
#[test]
fn the_observer_sees_the_search_progress_and_changes_nothing() {
    use std::cell::RefCell;
    let m = relay(8);
    let s = Settings::default();
    let seen = RefCell::new(Vec::new());
    let observe = |p: &mtlc::solve::Progress| seen.borrow_mut().push(*p);
    let observed = mtlc::solve::solve_observed(&m, &s, None, Some(&observe));
    let plain = solve(&m, &s, None);
    let seen = seen.into_inner();
    assert!(!seen.is_empty());
    assert_eq!(seen, observed.progress);
    assert_eq!((observed.nodes, &observed.x), (plain.nodes, &plain.x));
}

/// `Outcome::reached_gap` is the first progress entry within the gap, and the end of a solve
/// proven within it when no entry is (here: its progress cleared).
#[test]
fn reached_gap_is_the_first_entry_within_it_or_the_proven_end() {
    let mut out = solve(&relay(8), &Settings::default(), None);
    assert_eq!(out.status, Status::Optimal, "{out}");
    let rel = |p: &mtlc::solve::Progress| (p.objective - p.bound) / p.objective.abs().max(1e-9);
    let first = out.reached_gap(0.01).expect("proven within 1 %");
    assert!(rel(&first) <= 0.01);
    let before: Vec<_> = out.progress.iter().take_while(|p| **p != first).collect();
    assert!(
        before
            .iter()
            .all(|p| !p.objective.is_finite() || rel(p) > 0.01)
    );
    assert_eq!(out.reached_gap(-1.0), None);
    out.progress.clear();
    let end = out.reached_gap(0.01).expect("the proven end");
    assert_eq!((end.nodes, end.objective), (out.nodes, out.objective));
}

/// A relaxation whose deadline passes after its first `after` solves: a node (with the
/// incumbent's cutoff), polish, dive or strong-branching solve at any point of the search meets
/// it, without a clock in the test.
struct Expiring<R> {
    inner: R,
    after: u64,
    solves: u64,
}

impl<R: Relaxation> Expiring<R> {
    fn count(&mut self) {
        self.solves += 1;
        if self.solves > self.after {
            self.inner.set_deadline(Some(std::time::Instant::now()));
        }
    }
}

impl<R: Relaxation> Relaxation for Expiring<R> {
    fn n_vars(&self) -> usize {
        self.inner.n_vars()
    }
    fn solve(&mut self, lo: &[f64], hi: &[f64]) -> mtlc::solve::relaxation::RelaxOutcome {
        self.count();
        self.inner.solve(lo, hi)
    }
    fn solve_limited(
        &mut self,
        lo: &[f64],
        hi: &[f64],
        max_iterations: u64,
    ) -> mtlc::solve::relaxation::RelaxOutcome {
        self.count();
        self.inner.solve_limited(lo, hi, max_iterations)
    }
    fn solve_with_cutoff(
        &mut self,
        lo: &[f64],
        hi: &[f64],
        max_iterations: u64,
        cutoff: f64,
    ) -> mtlc::solve::relaxation::RelaxOutcome {
        self.count();
        self.inner.solve_with_cutoff(lo, hi, max_iterations, cutoff)
    }
    fn warm_starts(&self) -> bool {
        self.inner.warm_starts()
    }
    fn remember(&mut self) {
        self.inner.remember();
    }
    fn recall(&mut self) {
        self.inner.recall();
    }
    fn warm(&self) -> Option<mtlc::solve::relaxation::WarmStart> {
        self.inner.warm()
    }
    fn set_warm(&mut self, state: &mtlc::solve::relaxation::WarmStart) {
        self.inner.set_warm(state);
    }
}

/// Runs the bare search on `model` (no presolve) with a relaxation that expires after
/// `after` solves.
fn expiring_search<R: Relaxation>(
    model: &Model,
    inner: R,
    after: u64,
) -> mtlc::solve::bnb::SearchOutcome {
    let problem = mtlc::solve::bnb::Problem {
        lo: model.vars.iter().map(|v| v.lo).collect(),
        hi: model.vars.iter().map(|v| v.hi).collect(),
        binaries: (0..model.vars.len())
            .filter(|&j| model.vars[j].kind == VarKind::Binary)
            .collect(),
        propagator: None,
        order: Vec::new(),
        improve: None,
        construct: None,
        observe: None,
    };
    let mut relax = Expiring {
        inner,
        after,
        solves: 0,
    };
    mtlc::solve::bnb::search(
        &mut relax,
        &problem,
        &exact(),
        None,
        std::time::Instant::now(),
    )
}

/// Wherever the deadline passes inside a relaxation solve, the search ends with a time limit
/// (never "infeasible"), its bound is at most the true optimum and its incumbent is feasible.
fn deadline_inside_the_search_is_a_time_limit<R: Relaxation>(
    model: &Model,
    engine: impl Fn() -> R,
) {
    let truth = solve(model, &exact(), None);
    assert_eq!(truth.status, Status::Optimal, "{truth}");
    let (mut limited, mut with_incumbent) = (0, 0);
    for after in [0, 1, 2, 3, 5, 8, 13, 21, 34, 55, 89, 144, 233, 377] {
        let out = expiring_search(model, engine(), after);
        assert!(
            out.bound <= truth.objective + 1e-6 * (1.0 + truth.objective.abs()),
            "after {after} solves: bound {} above the optimum {}",
            out.bound,
            truth.objective
        );
        if let Some(inc) = &out.incumbent {
            assert!(is_feasible(model, &inc.x, 1e-6), "after {after} solves");
            assert!(inc.objective >= truth.objective - 1e-6 * (1.0 + truth.objective.abs()));
        }
        match out.status {
            Status::TimeLimit { incumbent } => {
                assert_eq!(incumbent, out.incumbent.is_some());
                limited += 1;
                with_incumbent += usize::from(incumbent);
            }
            // The search ended before the deadline met it.
            Status::Optimal => assert!(
                out.incumbent
                    .as_ref()
                    .is_some_and(|i| close(i.objective, truth.objective)),
                "after {after} solves"
            ),
            other => panic!("after {after} solves: {other}"),
        }
    }
    assert!(limited >= 5, "only {limited} searches met the deadline");
    assert!(
        with_incumbent >= 1,
        "no search met the deadline after a plan"
    );
}

#[test]
fn a_simplex_deadline_inside_the_search_is_a_time_limit() {
    let m = relay_like(&RelayLike {
        steps: 8,
        max_speed: None,
        ..RelayLike::default()
    });
    assert!(m.is_linear());
    deadline_inside_the_search_is_a_time_limit(&m, || {
        mtlc::solve::lp::Simplex::new(&m).expect("linear")
    });
    let out = expiring_search(&m, mtlc::solve::lp::Simplex::new(&m).expect("linear"), 0);
    assert_eq!(out.status, Status::TimeLimit { incumbent: false });
    assert_eq!(
        out.bound,
        f64::NEG_INFINITY,
        "a root the deadline stopped proves no bound"
    );
}

#[test]
fn a_clarabel_deadline_inside_the_search_is_a_time_limit() {
    let m = relay(6);
    assert!(!m.cones.is_empty());
    deadline_inside_the_search_is_a_time_limit(&m, || {
        ClarabelRelaxation::new(&m, 1e-7, 100).expect("assembles")
    });
}

/// Conflict analysis on the linear relay model: rows are learnt from pruned nodes and prune
/// later nodes before their relaxation is solved, and the search proves the same optimum as
/// without them.
#[test]
fn conflicts_prune_nodes_and_keep_the_optimum() {
    let m = relay_like(&RelayLike {
        steps: 14,
        window: 8,
        regions: 3,
        max_speed: None,
        ..RelayLike::default()
    });
    let on = solve(&m, &exact(), None);
    let off = solve(
        &m,
        &Settings {
            conflicts: false,
            ..exact()
        },
        None,
    );
    assert_eq!(on.status, Status::Optimal, "{on}");
    assert_eq!(off.status, Status::Optimal, "{off}");
    assert!(close(on.objective, off.objective), "{on} vs {off}");
    assert!(on.conflicts > 0 && on.conflict_prunes > 0, "{on:?}");
    assert_eq!((off.conflicts, off.conflict_prunes), (0, 0));
}
