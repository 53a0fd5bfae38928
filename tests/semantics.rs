//! Property tests of the finite-trace semantics against a naive evaluator written straight from
//! the paper's definitions (Section II-D) and from docs/language.md's for the past operators
//! (`O`, `H`, `S`; `Y` = `O[1,1]`, `X` = `F[1,1]`), and of progression and robustness.

use mtlc::diag::Span;
use mtlc::ir::{
    AtomKind, Cmp, FormulaId, FormulaKind, Formulas, Interval, Origin, SignalId, SignalRef,
};
use mtlc::semantics::{Evaluator, Samples, Verdict, progress};
use proptest::prelude::*;

/// A formula tree, turned into an arena by [`build`].
#[derive(Clone, Debug)]
enum T {
    Atom(usize, Cmp, i8),
    True,
    Not(Box<T>),
    And(Box<T>, Box<T>),
    Or(Box<T>, Box<T>),
    F(u32, Option<u32>, Box<T>),
    G(u32, Option<u32>, Box<T>),
    U(u32, Option<u32>, Box<T>, Box<T>),
    O(u32, Option<u32>, Box<T>),
    H(u32, Option<u32>, Box<T>),
    S(u32, Option<u32>, Box<T>, Box<T>),
}

fn interval() -> impl Strategy<Value = (u32, Option<u32>)> {
    (0u32..3, prop::option::weighted(0.8, 0u32..4)).prop_map(|(lo, w)| (lo, w.map(|w| lo + w)))
}

fn cmp() -> impl Strategy<Value = Cmp> {
    prop_oneof![Just(Cmp::Lt), Just(Cmp::Le), Just(Cmp::Gt), Just(Cmp::Ge)]
}

/// Future-only formulas (what the online monitor accepts).
fn tree() -> impl Strategy<Value = T> {
    tree_of(false)
}

/// Formulas with past operators too.
fn past_tree() -> impl Strategy<Value = T> {
    tree_of(true)
}

fn tree_of(past: bool) -> impl Strategy<Value = T> {
    let leaf = prop_oneof![
        8 => (0usize..2, cmp(), -1i8..=1).prop_map(|(s, c, r)| T::Atom(s, c, r)),
        1 => Just(T::True),
    ];
    leaf.prop_recursive(4, 16, 2, move |inner| {
        let past_ops = prop_oneof![
            (interval(), inner.clone()).prop_map(|((l, h), a)| T::O(l, h, Box::new(a))),
            (interval(), inner.clone()).prop_map(|((l, h), a)| T::H(l, h, Box::new(a))),
            (interval(), inner.clone(), inner.clone()).prop_map(|((l, h), a, b)| T::S(
                l,
                h,
                Box::new(a),
                Box::new(b)
            )),
        ];
        let future_ops = prop_oneof![
            inner.clone().prop_map(|a| T::Not(Box::new(a))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| T::And(Box::new(a), Box::new(b))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| T::Or(Box::new(a), Box::new(b))),
            (interval(), inner.clone()).prop_map(|((l, h), a)| T::F(l, h, Box::new(a))),
            (interval(), inner.clone()).prop_map(|((l, h), a)| T::G(l, h, Box::new(a))),
            (interval(), inner.clone(), inner).prop_map(|((l, h), a, b)| T::U(
                l,
                h,
                Box::new(a),
                Box::new(b)
            )),
        ];
        prop_oneof![
            6 => future_ops,
            if past { 3 } else { 0 } => past_ops,
        ]
    })
}

fn iv(lo: u32, hi: Option<u32>) -> Interval {
    hi.map_or(Interval::unbounded(lo), |h| Interval::bounded(lo, h))
}

fn build(f: &mut Formulas, t: &T) -> FormulaId {
    let sp = Span::default();
    let kind = match t {
        T::Atom(s, c, r) => {
            let a = f.add_atom(
                AtomKind::Linear {
                    terms: vec![(SignalRef::Plain(SignalId(*s as u32)), 1.0)],
                    cmp: *c,
                    rhs: f64::from(*r),
                },
                sp,
            );
            FormulaKind::Atom(a)
        }
        T::True => FormulaKind::True,
        T::Not(a) => FormulaKind::Not(build(f, a)),
        T::And(a, b) => FormulaKind::And(vec![build(f, a), build(f, b)]),
        T::Or(a, b) => FormulaKind::Or(vec![build(f, a), build(f, b)]),
        T::F(l, h, a) => FormulaKind::Eventually {
            interval: iv(*l, *h),
            body: build(f, a),
        },
        T::G(l, h, a) => FormulaKind::Always {
            interval: iv(*l, *h),
            body: build(f, a),
        },
        T::U(l, h, a, b) => FormulaKind::Until {
            lhs: build(f, a),
            rhs: build(f, b),
            interval: iv(*l, *h),
        },
        T::O(l, h, a) => FormulaKind::Once {
            interval: iv(*l, *h),
            body: build(f, a),
        },
        T::H(l, h, a) => FormulaKind::Historically {
            interval: iv(*l, *h),
            body: build(f, a),
        },
        T::S(l, h, a, b) => FormulaKind::Since {
            lhs: build(f, a),
            rhs: build(f, b),
            interval: iv(*l, *h),
        },
    };
    f.add(kind, sp, Origin::Direct)
}

fn trace() -> impl Strategy<Value = Vec<(i8, i8)>> {
    prop::collection::vec((-1i8..=1, -1i8..=1), 0..8)
}

fn samples(tr: &[(i8, i8)]) -> Samples {
    let mut s = Samples::new(tr.len());
    s.insert(
        SignalRef::Plain(SignalId(0)),
        tr.iter().map(|p| f64::from(p.0)).collect(),
    )
    .expect("column of the right length");
    s.insert(
        SignalRef::Plain(SignalId(1)),
        tr.iter().map(|p| f64::from(p.1)).collect(),
    )
    .expect("column of the right length");
    s
}

/// The naive evaluator: Definitions 1 and 2 of the paper, by recursion on the formula. `strong`
/// picks the view; for unbounded windows the witness index is capped a few steps past H, where
/// every subformula has settled to its constant.
struct Naive<'a> {
    tr: &'a [(i8, i8)],
}

impl Naive<'_> {
    fn atom(&self, t: &T, j: usize) -> Option<bool> {
        let T::Atom(s, c, r) = t else { return None };
        let (x, y) = *self.tr.get(j)?;
        let v = if *s == 0 { x } else { y };
        Some(match c {
            Cmp::Lt => v < *r,
            Cmp::Le => v <= *r,
            Cmp::Gt => v > *r,
            Cmp::Ge => v >= *r,
        })
    }

    /// A future window; an unbounded one capped past every index where a subformula can still
    /// change (H + the largest past reach a generated tree has, plus a margin).
    fn window(&self, j: usize, lo: u32, hi: Option<u32>) -> std::ops::RangeInclusive<usize> {
        let a = j + lo as usize;
        let b = hi.map_or(a.max(self.tr.len()) + 30, |h| j + h as usize);
        a..=b
    }

    /// The past window at j, the indices of j − [lo, hi] that are ≥ 0 (empty when j < lo):
    /// before index 0 there is no sample, so no witness and nothing to violate.
    fn past(&self, j: usize, lo: u32, hi: Option<u32>) -> Vec<usize> {
        let Some(top) = j.checked_sub(lo as usize) else {
            return Vec::new();
        };
        let bottom = hi.map_or(0, |h| j.saturating_sub(h as usize));
        (bottom..=top).collect()
    }

    fn sat(&self, strong: bool, t: &T, j: usize) -> bool {
        match t {
            T::Atom(..) => self.atom(t, j).unwrap_or(!strong),
            T::True => true,
            T::Not(a) => !self.sat(!strong, a, j),
            T::And(a, b) => self.sat(strong, a, j) && self.sat(strong, b, j),
            T::Or(a, b) => !(!self.sat(strong, a, j) && !self.sat(strong, b, j)),
            T::F(l, h, a) => self.until(strong, &T::True, a, j, *l, *h),
            T::G(l, h, a) => {
                let na = T::Not(a.clone());
                !self.until(!strong, &T::True, &na, j, *l, *h)
            }
            T::U(l, h, a, b) => self.until(strong, a, b, j, *l, *h),
            T::O(l, h, a) => self
                .past(j, *l, *h)
                .into_iter()
                .any(|k| self.sat(strong, a, k)),
            T::H(l, h, a) => self
                .past(j, *l, *h)
                .into_iter()
                .all(|k| self.sat(strong, a, k)),
            T::S(l, h, a, b) => self
                .past(j, *l, *h)
                .into_iter()
                .any(|k| self.sat(strong, b, k) && (k + 1..=j).all(|m| self.sat(strong, a, m))),
        }
    }

    fn until(&self, strong: bool, a: &T, b: &T, j: usize, lo: u32, hi: Option<u32>) -> bool {
        self.window(j, lo, hi)
            .any(|k| self.sat(strong, b, k) && (j..k).all(|m| self.sat(strong, a, m)))
    }

    fn rob(&self, strong: bool, t: &T, j: usize) -> f64 {
        let inf = if strong {
            f64::NEG_INFINITY
        } else {
            f64::INFINITY
        };
        match t {
            T::Atom(s, c, r) => self.tr.get(j).map_or(inf, |&(x, y)| {
                let v = f64::from(if *s == 0 { x } else { y });
                let r = f64::from(*r);
                match c {
                    Cmp::Lt | Cmp::Le => r - v,
                    Cmp::Gt | Cmp::Ge => v - r,
                }
            }),
            T::True => f64::INFINITY,
            T::Not(a) => -self.rob(!strong, a, j),
            T::And(a, b) => self.rob(strong, a, j).min(self.rob(strong, b, j)),
            T::Or(a, b) => self.rob(strong, a, j).max(self.rob(strong, b, j)),
            T::F(l, h, a) => self
                .window(j, *l, *h)
                .map(|k| self.rob(strong, a, k))
                .fold(f64::NEG_INFINITY, f64::max),
            T::G(l, h, a) => self
                .window(j, *l, *h)
                .map(|k| self.rob(strong, a, k))
                .fold(f64::INFINITY, f64::min),
            T::U(l, h, a, b) => self
                .window(j, *l, *h)
                .map(|k| {
                    (j..k)
                        .map(|m| self.rob(strong, a, m))
                        .fold(self.rob(strong, b, k), f64::min)
                })
                .fold(f64::NEG_INFINITY, f64::max),
            T::O(l, h, a) => self
                .past(j, *l, *h)
                .into_iter()
                .map(|k| self.rob(strong, a, k))
                .fold(f64::NEG_INFINITY, f64::max),
            T::H(l, h, a) => self
                .past(j, *l, *h)
                .into_iter()
                .map(|k| self.rob(strong, a, k))
                .fold(f64::INFINITY, f64::min),
            T::S(l, h, a, b) => self
                .past(j, *l, *h)
                .into_iter()
                .map(|k| {
                    (k + 1..=j)
                        .map(|m| self.rob(strong, a, m))
                        .fold(self.rob(strong, b, k), f64::min)
                })
                .fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

/// L(φ) of the paper; `None` for unbounded formulas.
fn necessary_length(t: &T) -> Option<usize> {
    Some(match t {
        T::Atom(..) | T::True => 0,
        T::Not(a) => necessary_length(a)?,
        T::And(a, b) | T::Or(a, b) => necessary_length(a)?.max(necessary_length(b)?),
        T::F(_, h, a) | T::G(_, h, a) => necessary_length(a)? + (*h)? as usize,
        T::U(_, h, a, b) => necessary_length(a)?.max(necessary_length(b)?) + (*h)? as usize,
        T::O(l, _, a) | T::H(l, _, a) => necessary_length(a)?.saturating_sub(*l as usize),
        T::S(l, _, a, b) => {
            necessary_length(a)?.max(necessary_length(b)?.saturating_sub(*l as usize))
        }
    })
}

/// The textbook semantics over y⁰…y^H, only valid where every index read is ≤ H.
fn textbook(tr: &[(i8, i8)], t: &T, j: usize) -> bool {
    let n = Naive { tr };
    match t {
        T::Atom(..) => n.atom(t, j).expect("index within the trace"),
        T::True => true,
        T::Not(a) => !textbook(tr, a, j),
        T::And(a, b) => textbook(tr, a, j) && textbook(tr, b, j),
        T::Or(a, b) => textbook(tr, a, j) || textbook(tr, b, j),
        T::F(l, h, a) => n.window(j, *l, *h).any(|k| textbook(tr, a, k)),
        T::G(l, h, a) => n.window(j, *l, *h).all(|k| textbook(tr, a, k)),
        T::U(l, h, a, b) => n
            .window(j, *l, *h)
            .any(|k| textbook(tr, b, k) && (j..k).all(|m| textbook(tr, a, m))),
        T::O(l, h, a) => n.past(j, *l, *h).into_iter().any(|k| textbook(tr, a, k)),
        T::H(l, h, a) => n.past(j, *l, *h).into_iter().all(|k| textbook(tr, a, k)),
        T::S(l, h, a, b) => n
            .past(j, *l, *h)
            .into_iter()
            .any(|k| textbook(tr, b, k) && (k + 1..=j).all(|m| textbook(tr, a, m))),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1024))]

    #[test]
    fn fast_equals_naive_and_views_are_consistent(t in past_tree(), tr in trace()) {
        let mut f = Formulas::new();
        let root = build(&mut f, &t);
        let neg = f.add(FormulaKind::Not(root), Span::default(), Origin::Direct);
        let s = samples(&tr);
        let ev = Evaluator::new(&f, &[], &s);
        let sig = ev.verdicts(root).unwrap();
        let nsig = ev.verdicts(neg).unwrap();
        let naive = Naive { tr: &tr };
        for j in 0..=tr.len() + 4 {
            let v = sig.at(j);
            prop_assert_eq!(v.strong(), naive.sat(true, &t, j), "strong at {}", j);
            prop_assert_eq!(v.weak(), naive.sat(false, &t, j), "weak at {}", j);
            prop_assert!(!v.strong() || v.weak());
            prop_assert_eq!(nsig.at(j).strong(), !v.weak());
            prop_assert_eq!(nsig.at(j).weak(), !v.strong());
        }
    }

    #[test]
    fn determined_within_the_necessary_length(t in past_tree(), tr in trace()) {
        let Some(l) = necessary_length(&t) else { return Ok(()) };
        let mut f = Formulas::new();
        let root = build(&mut f, &t);
        let s = samples(&tr);
        let sig = Evaluator::new(&f, &[], &s).verdicts(root).unwrap();
        for j in 0..tr.len() {
            if j + l < tr.len() {
                let truth = textbook(&tr, &t, j);
                prop_assert_eq!(sig.at(j).strong(), truth);
                prop_assert_eq!(sig.at(j).weak(), truth);
            }
        }
    }

    #[test]
    fn robustness_matches_naive_and_verdict(t in past_tree(), tr in trace()) {
        let mut f = Formulas::new();
        let root = build(&mut f, &t);
        let s = samples(&tr);
        let ev = Evaluator::new(&f, &[], &s);
        let sig = ev.verdicts(root).unwrap();
        let rob = ev.robustness_signal(root).unwrap();
        let naive = Naive { tr: &tr };
        for j in 0..=tr.len() + 4 {
            let (a, b) = (rob.at(j).strong, rob.at(j).weak);
            prop_assert_eq!(a, naive.rob(true, &t, j), "strong robustness at {}", j);
            prop_assert_eq!(b, naive.rob(false, &t, j), "weak robustness at {}", j);
            prop_assert!(a <= b);
            let v = sig.at(j);
            if a > 0.0 { prop_assert!(v.strong()); }
            if a < 0.0 { prop_assert!(!v.strong()); }
            if b > 0.0 { prop_assert!(v.weak()); }
            if b < 0.0 { prop_assert_eq!(v, Verdict::Violated); }
        }
    }

    #[test]
    fn progression_then_residual_equals_whole_trace(t in past_tree(), tr in trace(), cut in 0usize..9) {
        let mut f = Formulas::new();
        let root = build(&mut f, &t);
        let s = samples(&tr);
        let whole = Evaluator::new(&f, &[], &s).verdict(root).unwrap();
        let l = cut.min(tr.len());
        let history = s.prefix(l);
        let residual = progress(&f, &[], &history, root).unwrap();
        prop_assert_eq!(residual.verdict(&f, &[], &s).unwrap(), whole);
        for (_, at) in residual.literals() {
            prop_assert!(at >= l);
        }
        for (_, at) in residual.future_nodes() {
            prop_assert!(at >= l);
        }
        let on_history = Evaluator::new(&f, &[], &history).verdict(root).unwrap();
        prop_assert_eq!(residual.verdict(&f, &[], &history).unwrap(), on_history);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn fixed_index_is_the_shortest_deciding_prefix(t in past_tree(), tr in trace()) {
        let mut m = mtlc::ir::Mission::default();
        let root = build(&mut m.formulas, &t);
        let s = samples(&tr);
        let last = Evaluator::new(&m.formulas, &[], &s).verdict(root).unwrap();
        let fixed = mtlc::semantics::check::fixed_index(&m, &s, root, last).unwrap();
        let brute = (0..tr.len()).find(|k| {
            let p = s.prefix(k + 1);
            Evaluator::new(&m.formulas, &[], &p).verdict(root).unwrap() == last
        });
        prop_assert_eq!(fixed, brute);
    }
}

#[test]
fn progression_of_a_bounded_window_anchors_its_future_part() {
    let mut f = Formulas::new();
    let root = build(&mut f, &T::G(0, Some(4), Box::new(T::Atom(0, Cmp::Gt, 0))));
    let s = samples(&[(1, 0), (1, 0)]);
    let r = progress(&f, &[], &s, root).unwrap();
    assert!(r.literals().is_empty());
    assert_eq!(
        r.root(),
        &mtlc::semantics::RNode::Always {
            body: root_body(&f, root),
            from: 2,
            to: Some(4)
        },
        "the future part of the window is one anchored node"
    );
    let s = samples(&[(1, 0), (0, 0)]);
    assert!(progress(&f, &[], &s, root).unwrap().is_false());
}

fn root_body(f: &Formulas, root: mtlc::ir::FormulaId) -> mtlc::ir::FormulaId {
    match f.kind(root) {
        mtlc::ir::FormulaKind::Always { body, .. } => *body,
        other => panic!("expected G, found {other:?}"),
    }
}

/// A mission with the plain signals `x`, `y` and one spec `s` rooted at `t`.
fn monitored(t: &T) -> mtlc::ir::Mission {
    let mut m = mtlc::ir::Mission::default();
    for name in ["x", "y"] {
        m.signals.push(mtlc::ir::Signal {
            name: mtlc::ir::Spanned::new(name.to_string(), Span::default()),
        });
    }
    let root = build(&mut m.formulas, t);
    m.specs.push(mtlc::ir::Spec {
        name: mtlc::ir::Spanned::new("s".to_string(), Span::default()),
        root,
        span: Span::default(),
    });
    m
}

fn longer_trace() -> impl Strategy<Value = Vec<(i8, i8)>> {
    prop::collection::vec((-1i8..=1, -1i8..=1), 0..40)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// The verdicts streamed by the online monitor, polled after arbitrary runs of appended
    /// samples, are the offline evaluator's at every index of the whole trace; every index is
    /// reported once, in order; an index reported before the end is decided; and a bounded
    /// formula never keeps more than L(φ) samples after a poll.
    #[test]
    fn streamed_verdicts_equal_the_offline_ones(
        t in tree(),
        tr in longer_trace(),
        cuts in prop::collection::vec(0usize..6, 40),
    ) {
        let m = monitored(&t);
        let specs: Vec<&mtlc::ir::Spec> = m.specs.iter().collect();
        let mut mon = mtlc::semantics::Monitor::new(&m, &specs).unwrap();
        let names: Vec<String> = mon.columns().to_vec();
        prop_assert!(names.iter().all(|c| c == "x" || c == "y"));
        let offline = Evaluator::new(&m.formulas, &[], &samples(&tr))
            .verdicts(m.specs[0].root)
            .unwrap();
        let bound = necessary_length(&t);
        let mut seen = Vec::new();
        let mut cut = cuts.iter().cycle();
        let mut until_poll = *cut.next().unwrap_or(&0);
        for (k, (x, y)) in tr.iter().enumerate() {
            let row: Vec<f64> = names
                .iter()
                .map(|c| f64::from(if c == "x" { *x } else { *y }))
                .collect();
            mon.append(&row).unwrap();
            if until_poll == 0 || k + 1 == tr.len() {
                let d = mon.poll().unwrap();
                prop_assert_eq!(d.first, seen.len());
                for (j, v) in d.rows() {
                    prop_assert!(v[0] != Verdict::Undetermined, "index {} reported undecided", j);
                    seen.push(v[0]);
                }
                if let Some(l) = bound {
                    prop_assert!(mon.retained() <= l, "{} held, L = {}", mon.retained(), l);
                }
                until_poll = *cut.next().unwrap_or(&0);
            } else {
                until_poll -= 1;
            }
        }
        let rest = mon.finish().unwrap();
        prop_assert_eq!(rest.first, seen.len());
        seen.extend(rest.rows().map(|(_, v)| v[0]));
        prop_assert_eq!(&seen[..], offline.values());
    }
}

#[test]
fn monitor_rejects_bad_rows_with_codes() {
    let body = T::And(
        Box::new(T::Atom(0, Cmp::Gt, 0)),
        Box::new(T::Atom(1, Cmp::Lt, 1)),
    );
    let m = monitored(&T::F(0, Some(2), Box::new(body)));
    let specs: Vec<&mtlc::ir::Spec> = m.specs.iter().collect();
    let mut mon = mtlc::semantics::Monitor::new(&m, &specs).unwrap();
    assert_eq!(mon.columns(), ["x", "y"]);
    let short = mon.append(&[1.0]).unwrap_err();
    assert_eq!(short.code.as_str(), "E0503");
    let nan = mon.append(&[1.0, f64::NAN]).unwrap_err();
    assert_eq!(nan.code.as_str(), "E0505");
    assert!(nan.message.contains("`y`"), "{}", nan.message);
    assert!(mon.is_empty(), "a rejected row is not kept");
    let d = mon.push(&[1.0, 0.0]).unwrap();
    assert_eq!(
        d.rows().collect::<Vec<_>>(),
        [(0, &[Verdict::Satisfied][..])]
    );
}

/// The CSV path: the rows streamed for a trace are the offline verdicts, whatever the
/// mission's specs, and each row is written once.
#[test]
fn monitor_csv_writes_every_index_once() {
    let src = "signal x, y;\nspec a = G[0, 3] (x > 0);\nspec b = x > 0 U[1, 2] y < 0;\n";
    let analysed = mtlc::compile(src).unwrap();
    let m = &analysed.mission;
    let mut csv = String::from("time,y,x\n");
    let xs = [1.0, 2.0, -1.0, 3.0, 1.0, 1.0, 0.5, 2.0];
    let ys = [1.0, -1.0, 1.0, -2.0, 1.0, 1.0, -1.0, 1.0];
    for (k, (x, y)) in xs.iter().zip(&ys).enumerate() {
        csv.push_str(&format!("{k},{y},{x}\n"));
    }
    let specs: Vec<&mtlc::ir::Spec> = m.specs.iter().collect();
    let mut out = Vec::new();
    let summary = mtlc::semantics::monitor_csv(csv.as_bytes(), m, &specs, &mut out)
        .unwrap()
        .unwrap();
    assert_eq!(summary.samples, xs.len());
    let text = String::from_utf8(out).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("index,time,a,b"));
    let trace = mtlc::semantics::Trace::parse(&csv).unwrap();
    let s = trace.samples(m).unwrap();
    let ev = Evaluator::new(&m.formulas, &m.regions, &s);
    let (va, vb) = (
        ev.verdicts(m.specs[0].root).unwrap(),
        ev.verdicts(m.specs[1].root).unwrap(),
    );
    let expected: Vec<String> = (0..xs.len())
        .map(|j| format!("{j},{j},{},{}", va.at(j).as_str(), vb.at(j).as_str()))
        .collect();
    assert_eq!(lines.collect::<Vec<_>>(), expected);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// `check --signal`: the table of a spec and of sub-formulas picked at random (evaluated in
    /// one pass) equals, at every index j, what the single-index checker (`check_samples`, which
    /// reports index 0) says of F[j, j] ψ: (y, 0) ⊨ F[j, j] ψ iff (y, j) ⊨ ψ in both views, and
    /// its robustness at 0 is ψ's at j in both. The spec's values also equal the naive
    /// evaluator's at j. The CSV reads back to the same verdicts and numbers.
    #[test]
    fn signal_equals_the_single_index_checker_at_every_index(
        t in tree(),
        tr in longer_trace(),
        picks in prop::collection::vec(any::<prop::sample::Index>(), 0..3),
    ) {
        use mtlc::semantics::signal::{Target, signals};
        let mut m = monitored(&t);
        let root = m.specs[0].root;
        let nodes = m.formulas.post_order(&[root]);
        let mut targets = vec![Target { name: "s".into(), root }];
        for (k, p) in picks.iter().enumerate() {
            targets.push(Target { name: format!("sub{k}"), root: nodes[p.index(nodes.len())] });
        }
        let s = samples(&tr);
        let table = signals(&m, &s, targets.clone()).unwrap();
        let naive = Naive { tr: &tr };
        for (i, target) in targets.iter().enumerate() {
            for j in 0..tr.len() {
                let at_j = m.formulas.add(
                    FormulaKind::Eventually {
                        interval: Interval::bounded(j as u32, j as u32),
                        body: target.root,
                    },
                    Span::default(),
                    Origin::Direct,
                );
                let spec = mtlc::ir::Spec {
                    name: mtlc::ir::Spanned::new("at_j".to_string(), Span::default()),
                    root: at_j,
                    span: Span::default(),
                };
                let rep = mtlc::semantics::check::check_samples(&m, &s, None, &[&spec]).unwrap();
                let (v, r) = (table.verdicts[i].at(j), table.robustness[i].at(j));
                prop_assert_eq!(v, rep.specs[0].verdict, "{} verdict at {}", &target.name, j);
                prop_assert_eq!(r.strong, rep.specs[0].robustness.strong, "{} ρ_S at {}", &target.name, j);
                prop_assert_eq!(r.weak, rep.specs[0].robustness.weak, "{} ρ_W at {}", &target.name, j);
                if i == 0 {
                    prop_assert_eq!(v.strong(), naive.sat(true, &t, j));
                    prop_assert_eq!(v.weak(), naive.sat(false, &t, j));
                    prop_assert_eq!(r.strong, naive.rob(true, &t, j));
                    prop_assert_eq!(r.weak, naive.rob(false, &t, j));
                }
            }
        }
        let times: Vec<f64> = (0..tr.len()).map(|k| k as f64 * 0.5).collect();
        let mut csv = Vec::new();
        table.write_csv(&times, &mut csv).unwrap();
        let text = String::from_utf8(csv).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        prop_assert_eq!(header.len(), 2 + 4 * targets.len());
        prop_assert_eq!(header[2], "s.strong");
        let mut rows = 0;
        for (j, line) in lines.enumerate() {
            let cells: Vec<&str> = line.split(',').collect();
            prop_assert_eq!(cells[0].parse::<usize>().unwrap(), j);
            prop_assert_eq!(cells[1].parse::<f64>().unwrap(), times[j]);
            for i in 0..targets.len() {
                let c = &cells[2 + 4 * i..6 + 4 * i];
                let v = table.verdicts[i].at(j);
                prop_assert_eq!(c[0], if v.strong() { "1" } else { "0" });
                prop_assert_eq!(c[1], if v.weak() { "1" } else { "0" });
                prop_assert_eq!(c[2].parse::<f64>().unwrap(), table.robustness[i].at(j).strong);
                prop_assert_eq!(c[3].parse::<f64>().unwrap(), table.robustness[i].at(j).weak);
            }
            rows += 1;
        }
        prop_assert_eq!(rows, tr.len());
    }
}

/// An until whose window starts later than the current index (`U[a,b]`, a > 0).
fn delayed_until() -> impl Strategy<Value = (u32, Option<u32>, T, T)> {
    let atom = || (0usize..2, cmp(), -1i8..=1).prop_map(|(s, c, r)| T::Atom(s, c, r));
    (
        1u32..5,
        prop::option::weighted(0.8, 0u32..5),
        atom(),
        atom(),
    )
        .prop_map(|(lo, w, a, b)| (lo, w.map(|w| lo + w), a, b))
}

/// (y, j) ⊨ φ₁ U_[a,b] φ₂ written out from the definition: some j′ ∈ [j + a, j + b] (every
/// j′ ≥ j + a when unbounded) satisfies φ₂, and every j″ ∈ [j, j′) satisfies φ₁ — in particular
/// the indices [j, j + a) before the window opens. Atoms past H: strongly false, weakly true.
fn delayed_until_by_definition(
    tr: &[(i8, i8)],
    strong: bool,
    (lo, hi): (u32, Option<u32>),
    a: &T,
    b: &T,
    j: usize,
) -> bool {
    let n = Naive { tr };
    let holds = |t: &T, k: usize| n.atom(t, k).unwrap_or(!strong);
    let last = hi.map_or(j + lo as usize + tr.len() + 1, |h| j + h as usize);
    (j + lo as usize..=last).any(|w| holds(b, w) && (j..w).all(|m| holds(a, m)))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1024))]

    #[test]
    fn delayed_start_until_equals_its_definition(
        (lo, hi, a, b) in delayed_until(),
        tr in trace(),
    ) {
        let t = T::U(lo, hi, Box::new(a.clone()), Box::new(b.clone()));
        let mut f = Formulas::new();
        let root = build(&mut f, &t);
        let s = samples(&tr);
        let sig = Evaluator::new(&f, &[], &s).verdicts(root).unwrap();
        for j in 0..=tr.len() + 2 {
            for strong in [true, false] {
                let want = delayed_until_by_definition(&tr, strong, (lo, hi), &a, &b, j);
                let got = if strong { sig.at(j).strong() } else { sig.at(j).weak() };
                prop_assert_eq!(got, want, "strong {} at {}", strong, j);
            }
        }
    }
}

#[test]
fn constants_keep_their_value_past_the_trace() {
    // ⊤ and ⊥ are not atoms: they read no sample, so past H they are what they are (⊤ holds on
    // every continuation, ⊥ on none), unlike an atom, which is strongly false and weakly true
    // there. So `G[0,5] true` over three samples is strongly satisfied and `F[0,5] false`
    // strongly violated, while `G[0,5] (x >= -1)` (true at every sample, least margin 0 at x = -1)
    // is only undetermined.
    let tr = [(0, 0), (1, 0), (-1, 0)];
    let s = samples(&tr);
    let cases = [
        (T::G(0, Some(5), Box::new(T::True)), Verdict::Satisfied),
        (T::F(3, Some(5), Box::new(T::True)), Verdict::Satisfied),
        (
            T::F(0, Some(5), Box::new(T::Not(Box::new(T::True)))),
            Verdict::Violated,
        ),
        (
            T::G(0, Some(5), Box::new(T::Atom(0, Cmp::Ge, -1))),
            Verdict::Undetermined,
        ),
    ];
    for (t, want) in cases {
        let mut f = Formulas::new();
        let root = build(&mut f, &t);
        let ev = Evaluator::new(&f, &[], &s);
        assert_eq!(ev.verdict(root).unwrap(), want, "{t:?}");
        let r = ev.robustness(root).unwrap();
        match want {
            Verdict::Satisfied => assert_eq!((r.strong, r.weak), (f64::INFINITY, f64::INFINITY)),
            Verdict::Violated => {
                assert_eq!((r.strong, r.weak), (f64::NEG_INFINITY, f64::NEG_INFINITY))
            }
            Verdict::Undetermined => assert_eq!((r.strong, r.weak), (f64::NEG_INFINITY, 0.0)),
        }
    }
}

#[test]
fn next_and_previous_are_one_step_windows_with_their_ends() {
    let src = "signal x;\nspec nx = X (x > 0);\nspec pv = Y (x > 0);\nspec wp = !Y !(x > 0);\n";
    let m = mtlc::compile(src).unwrap().mission;
    let s = {
        let mut s = Samples::new(2);
        s.insert(SignalRef::Plain(SignalId(0)), vec![1.0, -1.0])
            .unwrap();
        s
    };
    let ev = Evaluator::new(&m.formulas, &m.regions, &s);
    let at = |name: &str| ev.verdicts(m.spec(name).unwrap().root).unwrap();
    use Verdict::{Satisfied as S, Undetermined as U, Violated as V};
    let nx = at("nx");
    assert_eq!(
        [nx.at(0), nx.at(1), nx.at(2)],
        [V, U, U],
        "X at H: no next sample"
    );
    let pv = at("pv");
    assert_eq!(
        [pv.at(0), pv.at(1), pv.at(2), pv.at(3)],
        [V, S, V, U],
        "Y at 0: no previous sample, so false; at H + 1 it still reads y^H"
    );
    let wp = at("wp");
    assert_eq!(wp.at(0), S, "the weak previous holds at 0");
    assert_eq!(
        mtlc::ir::print::formula(&m, m.spec("pv").unwrap().root),
        "Y x > 0"
    );
}
