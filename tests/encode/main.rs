//! The encoder against a reference weak semantics, on hand-built missions.

mod missions;

use std::collections::BTreeSet;

use missions::{Build, always, double_integrator, paper, paper_history, relay};
use mtlc::diag::codes;
use mtlc::ir::{
    AtomKind, Cmp, FormulaId, FormulaKind, Formulas, Interval, Mission, RegionKind, ServiceForm,
    SignalRef, SpecId,
};
use mtlc::milp::encode::{
    DistanceEncoding, EncodeInput, EncodeOptions, Encoded, Encoding, Lit, MarginScope, Norm,
    Objective, View, check_point, encode,
};
use mtlc::milp::{Model, Role, Sense, VarKind};
use nalgebra::{DMatrix, DVector};

const TOL: f64 = 1e-7;

/// A 1-D double-integrator relay (u ∈ [−1, 1]) and its discrete matrices.
fn mission_1d() -> (Mission, DMatrix<f64>, DMatrix<f64>) {
    let (model, ad, bd) = double_integrator(1, 1.0);
    let m = Mission {
        relay: Some(relay(model, 1.0)),
        ..Mission::default()
    };
    (m, ad, bd)
}

fn lin(b: &mut Build, coef: f64, cmp: Cmp, rhs: f64) -> FormulaId {
    b.atom(AtomKind::Linear {
        terms: vec![(SignalRef::Relay(0), coef)],
        cmp,
        rhs,
    })
}

fn holds(v: f64, cmp: Cmp, rhs: f64) -> bool {
    match cmp {
        Cmp::Lt => v < rhs,
        Cmp::Le => v <= rhs,
        Cmp::Gt => v > rhs,
        Cmp::Ge => v >= rhs,
    }
}

/// Exact truth of a relay-only atom at an output.
fn atom_at(m: &Mission, kind: &AtomKind, y: &[f64]) -> bool {
    match kind {
        AtomKind::Linear { terms, cmp, rhs } => {
            let v: f64 = terms
                .iter()
                .map(|(s, c)| match s {
                    SignalRef::Relay(k) => c * y[*k],
                    _ => f64::NAN,
                })
                .sum();
            holds(v, *cmp, *rhs)
        }
        AtomKind::InRegion { region, .. } => match &m.regions[region.index()].kind {
            RegionKind::Box { lo, hi } => (0..lo.len()).all(|k| lo[k] <= y[k] && y[k] <= hi[k]),
            _ => false,
        },
        AtomKind::Outside { region, .. } => match &m.regions[region.index()].kind {
            RegionKind::Box { lo, hi } => (0..lo.len()).any(|k| y[k] <= lo[k] || hi[k] <= y[k]),
            _ => false,
        },
        AtomKind::Dist { .. } => false,
    }
}

/// Reference semantics (Definitions 1 and 2): weak when `weak`, strong otherwise, over y^0..y^H.
fn sat(
    f: &Formulas,
    id: FormulaId,
    j: usize,
    weak: bool,
    h: usize,
    tr: &dyn Fn(usize, usize) -> bool,
) -> bool {
    let cap =
        |lo: usize, hi: Option<u32>, j: usize| (j + lo)..=(hi.map_or(h + 40, |b| j + b as usize));
    match f.kind(id) {
        FormulaKind::True => true,
        FormulaKind::False => false,
        FormulaKind::Atom(a) => {
            if j > h {
                weak
            } else {
                tr(a.index(), j)
            }
        }
        FormulaKind::Not(c) => !sat(f, *c, j, !weak, h, tr),
        FormulaKind::And(cs) => cs.iter().all(|c| sat(f, *c, j, weak, h, tr)),
        FormulaKind::Or(cs) => cs.iter().any(|c| sat(f, *c, j, weak, h, tr)),
        FormulaKind::Eventually { interval, body } => {
            cap(interval.lo as usize, fin(interval), j).any(|k| sat(f, *body, k, weak, h, tr))
        }
        FormulaKind::Always { interval, body } => {
            cap(interval.lo as usize, fin(interval), j).all(|k| sat(f, *body, k, weak, h, tr))
        }
        FormulaKind::Until { lhs, rhs, interval } => cap(interval.lo as usize, fin(interval), j)
            .any(|k| sat(f, *rhs, k, weak, h, tr) && (j..k).all(|i| sat(f, *lhs, i, weak, h, tr))),
        FormulaKind::Once { interval, body } => {
            past(interval, j).any(|k| sat(f, *body, k, weak, h, tr))
        }
        FormulaKind::Historically { interval, body } => {
            past(interval, j).all(|k| sat(f, *body, k, weak, h, tr))
        }
        FormulaKind::Since { lhs, rhs, interval } => past(interval, j).any(|k| {
            sat(f, *rhs, k, weak, h, tr) && (k + 1..=j).all(|i| sat(f, *lhs, i, weak, h, tr))
        }),
        FormulaKind::Service(_) => false,
    }
}

/// The indices of the past window j − I that are ≥ 0 (empty when j < lo).
fn past(iv: &Interval, j: usize) -> std::ops::RangeInclusive<usize> {
    match j.checked_sub(iv.lo as usize) {
        None => std::ops::RangeInclusive::new(1, 0),
        Some(top) => fin(iv).map_or(0, |b| j.saturating_sub(b as usize))..=top,
    }
}

fn fin(iv: &Interval) -> Option<u32> {
    match iv.hi {
        mtlc::ir::Bound::Finite(b) => Some(b),
        mtlc::ir::Bound::Unbounded => None,
    }
}

/// Simulates the 1-D double integrator: outputs y^0..y^{len(us)}, states likewise.
fn simulate(ad: &DMatrix<f64>, bd: &DMatrix<f64>, us: &[f64]) -> Vec<DVector<f64>> {
    let mut x = DVector::zeros(ad.nrows());
    let mut xs = vec![x.clone()];
    for u in us {
        x = ad * &x + bd * DVector::from_element(bd.ncols(), *u);
        xs.push(x.clone());
    }
    xs
}

/// Whether some assignment of the binaries makes the model feasible, with inputs, states and
/// outputs fixed to the trajectory and every other continuous variable at its greatest feasible
/// value (rows are z − … ≤ 0 in them, so the greatest fixpoint decides).
fn feasible_with(model: &Model, fixed: &[(usize, f64)]) -> bool {
    let bins: Vec<usize> = (0..model.vars.len())
        .filter(|i| model.vars[*i].kind == VarKind::Binary)
        .collect();
    assert!(
        bins.len() <= 12,
        "too many binaries to enumerate: {}",
        bins.len()
    );
    let mut known: BTreeSet<usize> = fixed.iter().map(|(i, _)| *i).collect();
    known.extend(bins.iter().copied());
    for mask in 0..(1u32 << bins.len()) {
        let mut x: Vec<f64> = model.vars.iter().map(|v| v.hi.min(1.0)).collect();
        for (i, v) in fixed {
            x[*i] = *v;
        }
        for (b, i) in bins.iter().enumerate() {
            x[*i] = f64::from((mask >> b) & 1);
        }
        for _ in 0..200 {
            let mut changed = false;
            for r in &model.rows {
                let viol = r.expr.eval(&x) - r.rhs;
                if viol <= TOL {
                    continue;
                }
                if let Some((v, c)) = r
                    .expr
                    .terms()
                    .iter()
                    .find(|(v, c)| *c > 0.0 && !known.contains(&v.index()))
                {
                    let nv = (x[v.index()] - viol / c).max(model.vars[v.index()].lo - 1.0);
                    if nv < x[v.index()] {
                        x[v.index()] = nv;
                        changed = true;
                    }
                }
            }
            if !changed {
                break;
            }
        }
        // compact selections `z − Σλ = 0` (or `−Σλ = −1`): the fixpoint made Σλ ≥ z where
        // possible; lowering the λ only relaxes their other rows
        for r in model.rows.iter().filter(|r| r.sense == Sense::Eq) {
            let mut surplus = r.rhs - r.expr.eval(&x);
            for (v, c) in r.expr.terms() {
                if *c < 0.0 && !known.contains(&v.index()) && surplus > 0.0 {
                    let cut = surplus.min(x[v.index()]);
                    x[v.index()] -= cut;
                    surplus -= cut;
                }
            }
        }
        if check_point(model, &x, TOL).is_empty() {
            return true;
        }
    }
    false
}

/// A per-sample function of an atom on samples (`atoms::robustness`, `atoms::scale`).
type PerAtom = fn(
    &AtomKind,
    &[mtlc::ir::Region],
    &mtlc::semantics::Samples,
) -> Result<Vec<f64>, mtlc::diag::Diagnostic>;

struct Case {
    m: Mission,
    ad: DMatrix<f64>,
    bd: DMatrix<f64>,
}

impl Case {
    /// Encodes spec 0 at step ℓ after the prefix inputs `pre`, horizon n.
    fn encode(
        &self,
        pre: &[f64],
        n: u32,
        opts: &EncodeOptions,
    ) -> Result<Encoded, mtlc::diag::Diagnostics> {
        let xs = simulate(&self.ad, &self.bd, pre);
        let history = self.history(&xs);
        let history_rho = self.history_rho(&xs, mtlc::semantics::atoms::robustness);
        let history_scale = self.history_rho(&xs, mtlc::semantics::atoms::scale);
        let x0 = xs[pre.len()].clone();
        let est: Vec<Vec<DVector<f64>>> = Vec::new();
        encode(
            &EncodeInput {
                mission: &self.m,
                spec: SpecId(0),
                a_d: &self.ad,
                b_d: &self.bd,
                step: pre.len() as u32,
                horizon: Some(n),
                x0: &x0,
                history: &history,
                history_rho: &history_rho,
                history_scale: &history_scale,
                estimates: &est,
            },
            opts,
        )
    }

    /// The atoms' robustness (or, with `atoms::scale`, scale) on the relay outputs of `xs`, by
    /// the checker's semantics.
    fn history_rho(&self, xs: &[DVector<f64>], per_atom: PerAtom) -> Vec<Vec<f64>> {
        let Some(relay) = self.m.relay.as_ref() else {
            return vec![vec![0.0; xs.len()]; self.m.formulas.atoms().len()];
        };
        let c = &relay.model.c;
        let mut s = mtlc::semantics::Samples::new(xs.len());
        for k in 0..c.nrows() {
            let col = xs.iter().map(|x| (c * x)[k]).collect();
            s.insert(SignalRef::Relay(k), col)
                .expect("one value per sample");
        }
        self.m
            .formulas
            .atoms()
            .iter()
            .map(|a| {
                // Atoms over other signals cannot be planned; the encoder reports them (E0403).
                per_atom(&a.kind, &self.m.regions, &s).unwrap_or_else(|_| vec![0.0; xs.len()])
            })
            .collect()
    }

    fn history(&self, xs: &[DVector<f64>]) -> Vec<Vec<bool>> {
        let Some(c) = self.m.relay.as_ref().map(|r| r.model.c.clone()) else {
            return vec![vec![false; xs.len()]; self.m.formulas.atoms().len()];
        };
        self.m
            .formulas
            .atoms()
            .iter()
            .map(|a| {
                xs.iter()
                    .map(|x| atom_at(&self.m, &a.kind, (&c * x).as_slice()))
                    .collect()
            })
            .collect()
    }

    fn weakly_sat(&self, xs: &[DVector<f64>]) -> bool {
        let h = self.history(xs);
        let root = self.m.specs[0].root;
        sat(&self.m.formulas, root, 0, true, xs.len() - 1, &|a, j| {
            h[a][j]
        })
    }
}

fn all_inputs(n: usize) -> Vec<Vec<f64>> {
    let mut out = vec![Vec::new()];
    for _ in 0..n {
        out = out
            .into_iter()
            .flat_map(|p| [-1.0, 0.0, 1.0].map(|u| [p.clone(), vec![u]].concat()))
            .collect();
    }
    out
}

/// For every input sequence of the horizon: the rows with the inputs fixed are feasible for some
/// binary assignment iff the trajectory weakly satisfies the spec.
fn check_iff(case: &Case, pre: &[f64], n: u32, encoding: Encoding) -> (usize, usize) {
    let enc = case.encode(
        pre,
        n,
        &EncodeOptions {
            objective: Some(Objective::feasibility()),
            encoding,
            ..EncodeOptions::default()
        },
    );
    let enc = match enc {
        Ok(e) => e,
        Err(d) => {
            let d: Vec<_> = d.into_iter().collect();
            assert_eq!(d[0].code, codes::E0405_VIOLATED, "{d:?}");
            for us in all_inputs(n as usize) {
                let xs = simulate(&case.ad, &case.bd, &[pre, &us].concat());
                assert!(!case.weakly_sat(&xs), "E0405 but {us:?} satisfies");
            }
            return (0, 0);
        }
    };
    let (mut yes, mut no) = (0, 0);
    for us in all_inputs(n as usize) {
        let full = [pre, &us].concat();
        let xs = simulate(&case.ad, &case.bd, &full);
        let mut fixed = Vec::new();
        for (q, u) in enc.u.iter().enumerate() {
            fixed.push((u[0].index(), us[q]));
        }
        for q in 0..n as usize {
            let xq = &xs[pre.len() + q + 1];
            for (k, v) in enc.x[q].iter().enumerate() {
                fixed.push((v.index(), xq[k]));
            }
            fixed.push((enc.y[q][0].index(), xq[0]));
        }
        let want = case.weakly_sat(&xs);
        let got = feasible_with(&enc.model, &fixed);
        assert_eq!(got, want, "inputs {us:?} after {pre:?}: trajectory {xs:?}");
        if want { yes += 1 } else { no += 1 }
    }
    (yes, no)
}

fn spec_cases() -> Vec<Case> {
    let mut out = Vec::new();
    for which in 0..4 {
        let (mut m, ad, bd) = mission_1d();
        let mut b = Build { m: &mut m };
        let d = b.boxr("D", &[-2.7], &[2.7]);
        let g = b.boxr("G", &[1.3], &[2.7]);
        let e = b.boxr("E", &[-0.7], &[-0.3]);
        let ind = b.inr(d);
        let gd = b.al(always(), ind);
        let root = match which {
            0 => {
                let ing = b.inr(g);
                let fg = b.ev(Interval::bounded(1, 3), ing);
                let ine = b.inr(e);
                let fe = b.ev(Interval::bounded(1, 2), ine);
                let nfe = b.not(fe);
                b.and(vec![gd, fg, nfe])
            }
            1 => {
                let lo = lin(&mut b, 1.0, Cmp::Le, 1.7);
                let hi = lin(&mut b, 1.0, Cmp::Ge, 0.8);
                let u = b.until(lo, hi, Interval::bounded(0, 4));
                let ine = b.inr(e);
                let o = b.or(vec![u, ine]);
                b.and(vec![gd, o])
            }
            2 => {
                let p = lin(&mut b, -1.0, Cmp::Lt, 0.2);
                let f = b.ev(Interval::bounded(0, 1), p);
                let gf = b.al(Interval::bounded(1, 3), f);
                let q = lin(&mut b, 1.0, Cmp::Gt, 1.2);
                let fq = b.ev(always(), q);
                b.and(vec![gf, fq])
            }
            _ => {
                let lo = lin(&mut b, 1.0, Cmp::Le, 0.7);
                let hi = lin(&mut b, 1.0, Cmp::Ge, 1.2);
                let u = b.until(lo, hi, Interval::bounded(1, 3));
                let nu = b.not(u);
                let ing = b.inr(g);
                let nf = b.not(ing);
                let gnf = b.al(Interval::bounded(0, 1), nf);
                b.or(vec![nu, gnf])
            }
        };
        b.spec("s", root);
        out.push(Case { m, ad, bd });
    }
    out
}

#[test]
fn feasible_iff_weakly_satisfied() {
    iff_for(Encoding::Standard);
}

#[test]
fn compact_feasible_iff_weakly_satisfied() {
    iff_for(Encoding::Compact);
}

fn iff_for(encoding: Encoding) {
    let (mut yes, mut no) = (0, 0);
    for (i, case) in spec_cases().iter().enumerate() {
        for pre in [vec![], vec![1.0, 0.0], vec![-1.0]] {
            let (y, n) = check_iff(case, &pre, 4, encoding);
            assert!(y + n == 0 || y + n == 81, "case {i}");
            yes += y;
            no += n;
        }
    }
    assert!(
        yes > 50 && no > 50,
        "both outcomes exercised: {yes} satisfying, {no} violating"
    );
}

/// Specs with past operators and next, whose windows reach into the history (folded to
/// constants) and past the horizon (where a past window still sees the planned outputs).
fn past_cases() -> Vec<Case> {
    let mut out = Vec::new();
    for which in 0..5 {
        let (mut m, ad, bd) = mission_1d();
        let mut b = Build { m: &mut m };
        let high = lin(&mut b, 1.0, Cmp::Ge, 1.2);
        let mid = lin(&mut b, 1.0, Cmp::Ge, 0.3);
        let low = lin(&mut b, 1.0, Cmp::Le, 0.7);
        let once = |b: &mut Build, lo, hi: Option<u32>, body| {
            let interval = hi.map_or(Interval::unbounded(lo), |h| Interval::bounded(lo, h));
            b.node(FormulaKind::Once { interval, body })
        };
        let root = match which {
            0 => {
                // G[0,3] (x >= 1.2 -> Y x >= 0.3) & F[1,4] x >= 1.2
                let prev = once(&mut b, 1, Some(1), mid);
                let nh = b.not(high);
                let imp = b.or(vec![nh, prev]);
                let g = b.al(Interval::bounded(0, 3), imp);
                let f = b.ev(Interval::bounded(1, 4), high);
                b.and(vec![g, f])
            }
            1 => {
                // F[2,4] (x <= 0.7 S[1,3] x >= 1.2)
                let since = b.node(FormulaKind::Since {
                    lhs: low,
                    rhs: high,
                    interval: Interval::bounded(1, 3),
                });
                b.ev(Interval::bounded(2, 4), since)
            }
            2 => {
                // G[1,4] H[0,2] x >= 0.3 | F O x <= 0.7 & !O[0,1] x >= 1.2
                let h = b.node(FormulaKind::Historically {
                    interval: Interval::bounded(0, 2),
                    body: mid,
                });
                let gh = b.al(Interval::bounded(1, 4), h);
                let o = once(&mut b, 0, None, low);
                let fo = b.ev(always(), o);
                let o1 = once(&mut b, 0, Some(1), high);
                let no1 = b.not(o1);
                let right = b.and(vec![fo, no1]);
                b.or(vec![gh, right])
            }
            3 => {
                // !(x >= 0.3 S x >= 1.2) & F[3,4] O[1,2] x >= 1.2 & F X x <= 0.7
                let since = b.node(FormulaKind::Since {
                    lhs: mid,
                    rhs: high,
                    interval: Interval::unbounded(0),
                });
                let ns = b.not(since);
                let o = once(&mut b, 1, Some(2), high);
                let fo = b.ev(Interval::bounded(3, 4), o);
                let x = b.ev(Interval::bounded(1, 1), low);
                let fx = b.ev(always(), x);
                b.and(vec![ns, fo, fx])
            }
            _ => {
                // G (Y x >= 1.2 -> x <= 0.7) & F (Y Y x >= 1.2)
                let prev = once(&mut b, 1, Some(1), high);
                let np = b.not(prev);
                let imp = b.or(vec![np, low]);
                let g = b.al(always(), imp);
                let pp = once(&mut b, 1, Some(1), prev);
                let f = b.ev(always(), pp);
                b.and(vec![g, f])
            }
        };
        b.spec("s", root);
        out.push(Case { m, ad, bd });
    }
    out
}

#[test]
fn past_and_next_feasible_iff_weakly_satisfied() {
    for encoding in [Encoding::Standard, Encoding::Compact] {
        let (mut yes, mut no) = (0, 0);
        for (i, case) in past_cases().iter().enumerate() {
            for pre in [vec![], vec![1.0, 0.0], vec![1.0, 1.0, -1.0]] {
                let (y, n) = check_iff(case, &pre, 4, encoding);
                assert!(y + n == 0 || y + n == 81, "case {i}");
                yes += y;
                no += n;
            }
        }
        assert!(
            yes > 50 && no > 50,
            "both outcomes exercised: {yes} satisfying, {no} violating"
        );
    }
}

#[test]
fn satisfied_window_produces_no_rows() {
    let (mut m, ad, bd) = mission_1d();
    let mut b = Build { m: &mut m };
    let p = lin(&mut b, 1.0, Cmp::Ge, 0.4);
    let f = b.ev(Interval::bounded(0, 5), p);
    b.spec("s", f);
    let case = Case { m, ad, bd };
    let enc = case
        .encode(&[1.0, 0.0], 5, &EncodeOptions::default())
        .expect("encodes");
    assert_eq!(enc.root, Lit::Const(true));
    assert_eq!(enc.model.n_binaries(), 0);
    assert!(
        enc.model
            .rows
            .iter()
            .all(|r| matches!(r.origin.role, Role::Dynamics | Role::Objective))
    );
    assert!(enc.stats.const_literals >= 1);
    let live = case
        .encode(&[-1.0, 1.0], 5, &EncodeOptions::default())
        .expect("encodes");
    assert!(
        live.model
            .rows
            .iter()
            .any(|r| r.origin.role == Role::Predicate)
    );
}

/// Under `MarginScope::Complements` a literal of the history holds within the re-checks'
/// tolerance relative to the numbers it compares, 1e-6 · (1 + s): at y = 1000 − 5e-5 the
/// literal `y >= 1000` misses by 5e-5, which the absolute 1e-6 read as violated and the
/// relative 1e-6 · (1 + 2000) reads as holding; a miss beyond that still violates, and without
/// the scope the history's exact truth decides.
#[test]
fn history_is_read_within_the_relative_tolerance() {
    let (mut m, ad, bd) = mission_1d();
    let mut b = Build { m: &mut m };
    let p = lin(&mut b, 1.0, Cmp::Ge, 1000.0);
    b.spec("s", p);
    let complements = EncodeOptions {
        margin_scope: MarginScope::Complements,
        ..EncodeOptions::default()
    };
    let at = |y: f64, opts: &EncodeOptions| {
        let mut s = mtlc::semantics::Samples::new(1);
        s.insert(SignalRef::Relay(0), vec![y]).expect("one sample");
        let history = mtlc::synth::history_truth(&m, &s).expect("truth");
        let rho = mtlc::synth::history_robustness(&m, &s).expect("robustness");
        let scale = mtlc::synth::history_scale(&m, &s).expect("scale");
        let x0 = DVector::from_vec(vec![y, 0.0]);
        let input = EncodeInput {
            mission: &m,
            spec: SpecId(0),
            a_d: &ad,
            b_d: &bd,
            step: 0,
            horizon: Some(3),
            x0: &x0,
            history: &history,
            history_rho: &rho,
            history_scale: &scale,
            estimates: &[],
        };
        (rho[0][0], encode(&input, opts))
    };
    let (rho, near) = at(1000.0 - 5e-5, &complements);
    assert!(rho < -1e-6, "the absolute rule reads {rho} as violated");
    assert_eq!(
        near.expect("within the relative tolerance").root,
        Lit::Const(true)
    );
    let (_, far) = at(1000.0 - 5e-3, &complements);
    let d = far.expect_err("beyond 1e-6 · (1 + 2000)");
    assert_eq!(d.iter().next().map(|d| d.code), Some(codes::E0405_VIOLATED));
    let (_, exact) = at(1000.0 - 5e-5, &EncodeOptions::default());
    assert!(exact.is_err(), "without the scope the exact truth decides");
}

#[test]
fn violated_history_names_the_conjunct() {
    let (mut m, ad, bd) = mission_1d();
    let mut b = Build { m: &mut m };
    let p = lin(&mut b, 1.0, Cmp::Ge, -0.2);
    let g = b.al(Interval::bounded(0, 2), p);
    let q = lin(&mut b, 1.0, Cmp::Le, 5.0);
    let fq = b.ev(always(), q);
    let root = b.and(vec![fq, g]);
    b.spec("s", root);
    let span = m.formulas.node(g).span;
    let case = Case { m, ad, bd };
    let err = case
        .encode(&[-1.0, 1.0], 3, &EncodeOptions::default())
        .expect_err("violated");
    let d = err.iter().next().expect("one diagnostic");
    assert_eq!(d.code, codes::E0405_VIOLATED);
    assert_eq!(d.labels[0].span, span);
    assert!(d.message.contains("`s`") && d.help.is_some());
    assert!(
        case.encode(&[1.0, -1.0], 3, &EncodeOptions::default())
            .is_ok()
    );
}

#[test]
fn g_f_window_reuses_one_literal_per_index() {
    let (mut m, ad, bd) = mission_1d();
    let mut b = Build { m: &mut m };
    let p = lin(&mut b, 1.0, Cmp::Ge, 0.9);
    let f = b.ev(Interval::bounded(0, 3), p);
    let g = b.al(always(), f);
    b.spec("s", g);
    let case = Case { m, ad, bd };
    let n = 12;
    let enc = case
        .encode(&[], n, &EncodeOptions::default())
        .expect("encodes");
    let lits = enc
        .model
        .vars
        .iter()
        .filter(|v| v.name.starts_with("z_a"))
        .count();
    assert!(lits <= n as usize, "{lits} literals for {n} indices");
    assert_eq!(enc.model.n_binaries(), lits);
    assert!(enc.stats.memo_hits > 0);
    let names: BTreeSet<&str> = enc.model.rows.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(names.len(), enc.model.rows.len(), "row names unique");
    let vnames: BTreeSet<&str> = enc.model.vars.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(vnames.len(), enc.model.vars.len(), "variable names unique");
}

#[test]
fn big_m_comes_from_reachability_and_required_regions() {
    let (mut m, ad, bd) = mission_1d();
    let mut b = Build { m: &mut m };
    let p = lin(&mut b, 1.0, Cmp::Ge, 1.3);
    let f = b.ev(Interval::bounded(1, 5), p);
    b.spec("s", f);
    let case = Case {
        m: m.clone(),
        ad: ad.clone(),
        bd: bd.clone(),
    };
    let enc = case
        .encode(&[1.0], 4, &EncodeOptions::default())
        .expect("encodes");
    // After u⁰ = 1 the state is (0.5, 1); q further steps of |u| ≤ 1 reach at most
    // 0.5 + q − q²/2 from below, so M = 1.3 − that at index 1 + q for −y ≤ −1.3.
    for q in 1..=4usize {
        let name = format!("pred_a0_t{}_f0", 1 + q);
        let row = enc.model.rows.iter().find(|r| r.name == name).expect("row");
        let z = row
            .expr
            .terms()
            .iter()
            .find(|(v, _)| enc.model.var(*v).kind == VarKind::Binary)
            .expect("binary");
        let qf = q as f64;
        assert!(
            (z.1 - (1.3 - 0.5 - qf + qf * qf / 2.0)).abs() < 1e-9,
            "{name}: {}",
            z.1
        );
        assert!((row.rhs + 1.3 - z.1).abs() < 1e-9);
    }
    let mut b = Build { m: &mut m };
    let d = b.boxr("D", &[-1.0], &[2.0]);
    let ind = b.inr(d);
    let gd = b.al(always(), ind);
    let root = m.specs[0].root;
    let mut b = Build { m: &mut m };
    let both = b.and(vec![root, gd]);
    m.specs[0].root = both;
    let case = Case { m, ad, bd };
    let enc = case
        .encode(&[1.0], 4, &EncodeOptions::default())
        .expect("encodes");
    let row = enc
        .model
        .rows
        .iter()
        .find(|r| r.name == "pred_a0_t5_f0")
        .expect("row");
    let z = row
        .expr
        .terms()
        .iter()
        .find(|(v, _)| enc.model.var(*v).kind == VarKind::Binary)
        .expect("binary");
    assert!(
        (z.1 - 2.3).abs() < 1e-9,
        "M over D ∩ reach is 1.3 + 1, got {}",
        z.1
    );
    assert!(
        enc.model
            .rows
            .iter()
            .any(|r| r.name.starts_with("pred_a1_t5")),
        "D is a hard row"
    );
}

fn first_code(r: Result<Encoded, mtlc::diag::Diagnostics>) -> &'static str {
    r.expect_err("fails")
        .iter()
        .next()
        .map_or("", |d| d.code.as_str())
}

#[test]
fn errors_have_codes() {
    let (mut m, ad, bd) = mission_1d();
    let mut b = Build { m: &mut m };
    let p = lin(&mut b, 1.0, Cmp::Le, 0.3);
    let f = b.ev(Interval::bounded(1, 4), p);
    b.spec("s", f);
    let base = Case {
        m: m.clone(),
        ad: ad.clone(),
        bd: bd.clone(),
    };
    let o = EncodeOptions::default();
    assert_eq!(first_code(base.encode(&[], 0, &o)), "E0402");
    let mut norelay = base.m.clone();
    norelay.relay = None;
    let c = Case {
        m: norelay,
        ad: ad.clone(),
        bd: bd.clone(),
    };
    assert_eq!(first_code(c.encode(&[], 3, &o)), "E0401");
    let mut free = base.m.clone();
    if let Some(r) = free.relay.as_mut() {
        r.input_bounds[0] = mtlc::ir::Range::FREE;
    }
    let c = Case {
        m: free,
        ad: ad.clone(),
        bd: bd.clone(),
    };
    let err = c.encode(&[], 3, &o).expect_err("unbounded");
    let d = err.iter().next().expect("diagnostic");
    assert_eq!(d.code, codes::E0404_UNBOUNDED);
    assert!(d.help.as_deref().unwrap_or("").contains("input bounds"));
    let mut plain = base.m.clone();
    let mut b = Build { m: &mut plain };
    let s = b.atom(AtomKind::Linear {
        terms: vec![(SignalRef::Plain(mtlc::ir::SignalId(0)), 1.0)],
        cmp: Cmp::Le,
        rhs: 0.0,
    });
    let fs = b.ev(Interval::bounded(1, 2), s);
    plain.specs[0].root = fs;
    let c = Case {
        m: plain,
        ad: ad.clone(),
        bd: bd.clone(),
    };
    assert_eq!(first_code(c.encode(&[], 3, &o)), "E0403");
    let mut truepos = base.m.clone();
    let mut b = Build { m: &mut truepos };
    let r = b.boxr("R", &[0.0], &[1.0]);
    let t = b.atom(AtomKind::InRegion {
        pos: mtlc::ir::PosRef::True(mtlc::ir::ExplorerId(0)),
        region: r,
    });
    let ft = b.ev(Interval::bounded(1, 2), t);
    truepos.specs[0].root = ft;
    let span = truepos.formulas.atoms()[1].span;
    let c = Case {
        m: truepos,
        ad: ad.clone(),
        bd: bd.clone(),
    };
    let err = c.encode(&[], 3, &o).expect_err("true position");
    let d = err.iter().next().expect("diagnostic");
    assert_eq!(d.code, codes::E0403_UNPLANNABLE);
    assert_eq!(d.labels[0].span, span);
    assert!(d.message.contains("true explorer position"));
    let mut svc = base.m.clone();
    let mut b = Build { m: &mut svc };
    let sv = b.node(FormulaKind::Service(ServiceForm::Strict));
    svc.specs[0].root = sv;
    let c = Case {
        m: svc,
        ad: ad.clone(),
        bd: bd.clone(),
    };
    assert_eq!(first_code(c.encode(&[], 3, &o)), "E0000");
    let poly = EncodeOptions {
        distance: DistanceEncoding::Polyhedral(2),
        ..EncodeOptions::default()
    };
    assert_eq!(first_code(base.encode(&[], 3, &poly)), "E0407");
}

fn paper_input<'a>(
    m: &'a Mission,
    ad: &'a DMatrix<f64>,
    bd: &'a DMatrix<f64>,
    x0: &'a DVector<f64>,
    hist: &'a [Vec<bool>],
    est: &'a [Vec<DVector<f64>>],
    n: u32,
) -> EncodeInput<'a> {
    EncodeInput {
        mission: m,
        spec: SpecId(0),
        a_d: ad,
        b_d: bd,
        step: 0,
        horizon: Some(n),
        x0,
        history: hist,
        history_rho: &[],
        history_scale: &[],
        estimates: est,
    }
}

#[test]
fn paper_spec_encodes_with_cones_and_polyhedra() {
    let n = 20;
    let (m, ad, bd, est) = paper(3, n, 20);
    let hist = paper_history(&m);
    let x0 = m.relay.as_ref().map(|r| r.x0.clone()).expect("relay");
    let input = paper_input(&m, &ad, &bd, &x0, &hist, &est, n as u32);
    let cone = encode(&input, &EncodeOptions::default()).expect("encodes");
    assert!(!cone.model.cones.is_empty());
    assert!(
        cone.model
            .cones
            .iter()
            .all(|c| c.origin.role == Role::Predicate)
    );
    // the required G (y in D) is hard rows and no binary
    assert!(
        cone.model
            .rows
            .iter()
            .any(|r| r.name.starts_with("pred_a") && r.expr.terms().len() == 1)
    );
    let poly = encode(
        &input,
        &EncodeOptions {
            distance: DistanceEncoding::Polyhedral(8),
            ..EncodeOptions::default()
        },
    )
    .expect("encodes");
    assert!(poly.model.cones.is_empty());
    assert!(poly.model.n_binaries() <= cone.model.n_binaries());
    assert!(poly.model.n_binaries() > 0);
    let compact = encode(
        &input,
        &EncodeOptions {
            encoding: Encoding::Compact,
            ..EncodeOptions::default()
        },
    )
    .expect("encodes");
    assert!(compact.model.n_binaries() > 0);
    let again = encode(&input, &EncodeOptions::default()).expect("encodes");
    assert_eq!(again.model, cone.model, "deterministic");
    for norm in [Norm::L1, Norm::L2, Norm::LInf] {
        let e = encode(
            &input,
            &EncodeOptions {
                objective: Some(Objective::effort(norm)),
                ..EncodeOptions::default()
            },
        )
        .expect("encodes");
        assert!(!e.model.objective.linear.terms().is_empty());
    }
}

#[test]
fn polyhedral_ball_is_inside_the_ball() {
    let (model, ad, bd) = double_integrator(3, 1.0);
    let mut m = Mission {
        relay: Some(relay(model, 1.0)),
        ..Mission::default()
    };
    let mut b = Build { m: &mut m };
    let ball = b.region(
        "B",
        RegionKind::Ball {
            center: DVector::from_column_slice(&[0.5, -0.5, 0.2]),
            radius: 1.0,
        },
    );
    let a = b.inr(ball);
    let f = b.ev(Interval::bounded(2, 2), a);
    b.spec("s", f);
    let hist = vec![vec![false]];
    let x0 = DVector::zeros(6);
    let est = Vec::new();
    let input = EncodeInput {
        mission: &m,
        spec: SpecId(0),
        a_d: &ad,
        b_d: &bd,
        step: 0,
        horizon: Some(2),
        x0: &x0,
        history: &hist,
        history_rho: &[],
        history_scale: &[],
        estimates: &est,
    };
    let enc = encode(
        &input,
        &EncodeOptions {
            distance: DistanceEncoding::Polyhedral(6),
            ..EncodeOptions::default()
        },
    )
    .expect("encodes");
    let rows: Vec<_> = enc
        .model
        .rows
        .iter()
        .filter(|r| r.origin.role == Role::Predicate)
        .collect();
    assert!(!rows.is_empty());
    // grid over a cube around the centre: points satisfying every facet with z = 1 lie in the ball
    let y = &enc.y[1];
    let mut inside = 0;
    for i in 0..=20 {
        for j in 0..=20 {
            for k in 0..=20 {
                let p = [
                    0.5 - 1.0 + 0.1 * i as f64,
                    -0.5 - 1.0 + 0.1 * j as f64,
                    0.2 - 1.0 + 0.1 * k as f64,
                ];
                let mut x = vec![0.0; enc.model.vars.len()];
                for (c, v) in y.iter().enumerate() {
                    x[v.index()] = p[c];
                }
                for r in &rows {
                    for (v, _) in r.expr.terms() {
                        if enc.model.var(*v).kind == VarKind::Binary {
                            x[v.index()] = 1.0;
                        }
                    }
                }
                if rows.iter().all(|r| r.expr.eval(&x) <= r.rhs + 1e-12) {
                    inside += 1;
                    let d =
                        ((p[0] - 0.5).powi(2) + (p[1] + 0.5).powi(2) + (p[2] - 0.2).powi(2)).sqrt();
                    assert!(d <= 1.0 + 1e-9, "{p:?} at distance {d}");
                }
            }
        }
    }
    assert!(inside > 100, "the approximation is not empty: {inside}");
}

/// The checker's robustness pair of spec 0 on the relay outputs of `xs`.
fn checker_robustness(case: &Case, xs: &[DVector<f64>]) -> mtlc::semantics::Robustness {
    let c = &case.m.relay.as_ref().expect("a relay").model.c;
    let mut s = mtlc::semantics::Samples::new(xs.len());
    for k in 0..c.nrows() {
        let col = xs.iter().map(|x| (c * x)[k]).collect();
        s.insert(SignalRef::Relay(k), col)
            .expect("one value per sample");
    }
    mtlc::semantics::Evaluator::new(&case.m.formulas, &case.m.regions, &s)
        .robustness(case.m.specs[0].root)
        .expect("relay atoms only")
}

/// For every input sequence, spec case, history prefix and view: with the inputs fixed, the
/// robustness model admits r = ρ (the checker's robustness of the whole trace, in that view)
/// and no r above it — maximising r gives ρ exactly — and it is infeasible iff ρ < 0 (the floor).
#[test]
fn robustness_is_encoded_exactly() {
    let mut counts = [0usize; 3];
    for (i, case) in spec_cases().iter().enumerate() {
        for pre in [vec![], vec![1.0, 0.0], vec![-1.0]] {
            for view in [View::Weak, View::Strong] {
                let n = 3u32;
                let opts = EncodeOptions {
                    objective: Some(Objective::max_robustness(view)),
                    ..EncodeOptions::default()
                };
                let enc = match case.encode(&pre, n, &opts) {
                    Ok(e) => e,
                    Err(d) => {
                        let d: Vec<_> = d.into_iter().collect();
                        assert_eq!(d[0].code, codes::E0405_VIOLATED, "{d:?}");
                        for us in all_inputs(n as usize) {
                            let xs = simulate(&case.ad, &case.bd, &[&pre[..], &us].concat());
                            let rho = checker_robustness(case, &xs);
                            let rho = if view == View::Weak {
                                rho.weak
                            } else {
                                rho.strong
                            };
                            assert!(rho < 0.0, "E0405 but {us:?} has robustness {rho}");
                        }
                        counts[2] += 1;
                        continue;
                    }
                };
                let r = enc.robustness.expect("a robustness variable");
                let rmax = enc.model.var(r).hi;
                for us in all_inputs(n as usize) {
                    let full = [&pre[..], &us].concat();
                    let xs = simulate(&case.ad, &case.bd, &full);
                    let rho = checker_robustness(case, &xs);
                    let rho = if view == View::Weak {
                        rho.weak
                    } else {
                        rho.strong
                    };
                    let mut fixed = Vec::new();
                    for (q, u) in enc.u.iter().enumerate() {
                        fixed.push((u[0].index(), us[q]));
                    }
                    for q in 0..n as usize {
                        let xq = &xs[pre.len() + q + 1];
                        for (k, v) in enc.x[q].iter().enumerate() {
                            fixed.push((v.index(), xq[k]));
                        }
                        fixed.push((enc.y[q][0].index(), xq[0]));
                    }
                    let with_r = |v: f64| {
                        let mut f = fixed.clone();
                        f.push((r.index(), v));
                        feasible_with(&enc.model, &f)
                    };
                    let what =
                        format!("case {i}, {view:?}, inputs {us:?} after {pre:?}: ρ = {rho}");
                    if rho < 0.0 {
                        assert!(!with_r(0.0), "{what}: feasible");
                        counts[1] += 1;
                        continue;
                    }
                    let best = rho.min(rmax);
                    assert!(with_r(best), "{what}: r = {best} infeasible (r̄ = {rmax})");
                    if best < rmax {
                        assert!(!with_r(best + 1e-3), "{what}: r above ρ feasible");
                    }
                    counts[0] += 1;
                }
            }
        }
    }
    assert!(
        counts[0] > 100 && counts[1] > 100,
        "both outcomes exercised: {counts:?}"
    );
}

/// A 2-D relay and one explorer whose estimate rests at (1.0, 0.5); specs over their distance.
fn dist_case(negated: bool) -> (Mission, DMatrix<f64>, DMatrix<f64>) {
    let (model, ad, bd) = double_integrator(2, 1.0);
    let (em, _, _) = double_integrator(2, 1.0);
    let mut m = Mission {
        relay: Some(relay(model, 1.0)),
        models: vec![em],
        ..Mission::default()
    };
    m.explorers.push(mtlc::ir::Explorer {
        name: mtlc::ir::Spanned::new("e".into(), mtlc::diag::Span::default()),
        model: mtlc::ir::ModelId(0),
        x0: DVector::zeros(4),
        dbar: mtlc::ir::Spanned::new(0.04, mtlc::diag::Span::default()),
        plant: mtlc::ir::Plant::Linear,
        span: mtlc::diag::Span::default(),
    });
    let mut b = Build { m: &mut m };
    let d = b.dist(0, 0.6, vec![0, 1]);
    let root = if negated {
        let nd = b.not(d);
        b.al(Interval::bounded(1, 3), nd)
    } else {
        b.ev(Interval::bounded(1, 3), d)
    };
    b.spec("s", root);
    (m, ad, bd)
}

/// Every input sequence of 3 steps in {−1, 0, 1}²: exact for the cone, sound (feasible ⇒
/// satisfied) for the polyhedral inner ball and the bounding-box complement.
#[test]
fn distance_atoms_against_reference() {
    let c = [1.0, 0.5];
    for (negated, distance, exact) in [
        (false, DistanceEncoding::Cone, true),
        (false, DistanceEncoding::Polyhedral(8), false),
        (true, DistanceEncoding::Cone, false),
    ] {
        let (m, ad, bd) = dist_case(negated);
        let hist = vec![vec![negated]];
        let x0 = DVector::zeros(4);
        let est = vec![vec![DVector::from_column_slice(&c); 4]];
        let input = EncodeInput {
            mission: &m,
            spec: SpecId(0),
            a_d: &ad,
            b_d: &bd,
            step: 0,
            horizon: Some(3),
            x0: &x0,
            history: &hist,
            history_rho: &[],
            history_scale: &[],
            estimates: &est,
        };
        let opts = EncodeOptions {
            objective: Some(Objective::feasibility()),
            distance,
            ..EncodeOptions::default()
        };
        let enc = encode(&input, &opts).expect("encodes");
        let (mut sat_feasible, mut sat_total) = (0, 0);
        let steps = [-1.0, 0.0, 1.0];
        for code in 0..729usize {
            let us: Vec<[f64; 2]> = (0..3)
                .map(|s| {
                    let k = code / 9usize.pow(s) % 9;
                    [steps[k % 3], steps[k / 3]]
                })
                .collect();
            let mut x = DVector::zeros(4);
            let mut fixed = Vec::new();
            let mut within = Vec::new();
            for (q, u) in us.iter().enumerate() {
                x = &ad * &x + &bd * DVector::from_column_slice(u);
                for k in 0..2 {
                    fixed.push((enc.u[q][k].index(), u[k]));
                    fixed.push((enc.y[q][k].index(), x[k]));
                }
                for k in 0..4 {
                    fixed.push((enc.x[q][k].index(), x[k]));
                }
                within.push(((x[0] - c[0]).powi(2) + (x[1] - c[1]).powi(2)).sqrt() <= 0.6);
            }
            let want = if negated {
                within.iter().all(|w| !w)
            } else {
                within.iter().any(|w| *w)
            };
            let got = feasible_with(&enc.model, &fixed);
            if exact {
                assert_eq!(got, want, "{us:?}");
            } else {
                assert!(!got || want, "feasible but violating: {us:?}");
            }
            sat_total += usize::from(want);
            sat_feasible += usize::from(got && want);
        }
        assert!(
            sat_total > 0 && sat_feasible > 0,
            "{distance:?} neg={negated}: {sat_feasible}/{sat_total}"
        );
    }
}

#[test]
fn quadratic_objective_is_diagonal_and_checked() {
    let (m, ad, bd) = mission_1d();
    let mut m = m;
    let mut b = Build { m: &mut m };
    let p = lin(&mut b, 1.0, Cmp::Le, 5.0);
    let g = b.al(always(), p);
    b.spec("s", g);
    let case = Case { m, ad, bd };
    let quad = |q: Vec<f64>, r: Vec<f64>| EncodeOptions {
        objective: Some(Objective {
            terms: vec![mtlc::ir::Weighted {
                weight: 1.0,
                term: mtlc::ir::Term::Quadratic {
                    q: DMatrix::from_diagonal(&DVector::from_vec(q)),
                    r: DMatrix::from_diagonal(&DVector::from_vec(r)),
                },
            }],
            floor: None,
        }),
        ..EncodeOptions::default()
    };
    let enc = case
        .encode(&[], 4, &quad(vec![1.0, 0.0], vec![0.5]))
        .expect("encodes");
    let terms = &enc.model.objective.quadratic;
    assert_eq!(
        terms.len(),
        4 + 4,
        "positions at 4 indices and 4 inputs, zero velocity weight dropped"
    );
    assert!(terms.iter().all(|(a, b, _)| a == b));
    assert!(
        terms
            .windows(2)
            .all(|w| (w[0].0, w[0].1) < (w[1].0, w[1].1))
    );
    assert!(terms.iter().any(|(v, _, w)| *v == enc.u[2][0] && *w == 0.5));
    assert_eq!(
        first_code(case.encode(&[], 4, &quad(vec![1.0], vec![0.5]))),
        "E0406"
    );
}
