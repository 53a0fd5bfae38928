//! Hand-built missions for the encoder's tests and benchmark (the parser is another stage).

use mtlc::diag::Span;
use mtlc::ir::{
    AtomKind, Bound, Cmp, Explorer, ExplorerId, FormulaId, FormulaKind, Interval, LinearModel,
    Mission, ModelId, Origin, Plant, PosRef, Range, Region, RegionId, RegionKind, Relay, Spanned,
    Spec,
};
use nalgebra::{DMatrix, DVector};

fn sp<T>(v: T) -> Spanned<T> {
    Spanned::new(v, Span::default())
}

fn names(p: &str, n: usize) -> Vec<Spanned<String>> {
    (0..n).map(|i| sp(format!("{p}{i}"))).collect()
}

/// A `dim`-D double integrator (states: positions then velocities, outputs: positions), its
/// exact discretisation with period `ts` (Ā, B̄).
pub fn double_integrator(dim: usize, ts: f64) -> (LinearModel, DMatrix<f64>, DMatrix<f64>) {
    let n = 2 * dim;
    let mut a = DMatrix::zeros(n, n);
    let mut b = DMatrix::zeros(n, dim);
    let mut c = DMatrix::zeros(dim, n);
    let mut ad = DMatrix::identity(n, n);
    let mut bd = DMatrix::zeros(n, dim);
    for k in 0..dim {
        a[(k, dim + k)] = 1.0;
        b[(dim + k, k)] = 1.0;
        c[(k, k)] = 1.0;
        ad[(k, dim + k)] = ts;
        bd[(k, k)] = 0.5 * ts * ts;
        bd[(dim + k, k)] = ts;
    }
    let model = LinearModel {
        name: sp("di".into()),
        states: names("x", n),
        inputs: names("u", dim),
        outputs: names("p", dim),
        a,
        b,
        d: DMatrix::zeros(dim, dim),
        c,
        time: mtlc::ir::Time::Continuous,
        span: Span::default(),
    };
    (model, ad, bd)
}

/// A relay with the given model, zero initial state and input bounds ±`umax` (∞ for none).
pub fn relay(model: LinearModel, umax: f64) -> Relay {
    let (ns, ni) = (model.n_states(), model.n_inputs());
    Relay {
        model,
        x0: DVector::zeros(ns),
        input_bounds: vec![
            Range {
                lo: -umax,
                hi: umax
            };
            ni
        ],
        state_bounds: vec![Range::FREE; ns],
    }
}

/// Builds formulas into a mission with distinct spans (node i spans i*10..i*10+5).
pub struct Build<'m> {
    /// The mission under construction.
    pub m: &'m mut Mission,
}

impl Build<'_> {
    fn span(&self) -> Span {
        let i = self.m.formulas.nodes().len() + self.m.formulas.atoms().len();
        Span::new(i * 10, i * 10 + 5)
    }
    pub fn node(&mut self, k: FormulaKind) -> FormulaId {
        let s = self.span();
        self.m.formulas.add(k, s, Origin::Direct)
    }
    pub fn atom(&mut self, k: AtomKind) -> FormulaId {
        let s = self.span();
        let a = self.m.formulas.add_atom(k, s);
        self.node(FormulaKind::Atom(a))
    }
    pub fn region(&mut self, name: &str, kind: RegionKind) -> RegionId {
        self.m.regions.push(Region {
            name: sp(name.into()),
            kind,
            span: Span::default(),
        });
        RegionId::from_index(self.m.regions.len() - 1)
    }
    pub fn boxr(&mut self, name: &str, lo: &[f64], hi: &[f64]) -> RegionId {
        self.region(
            name,
            RegionKind::Box {
                lo: DVector::from_column_slice(lo),
                hi: DVector::from_column_slice(hi),
            },
        )
    }
    pub fn inr(&mut self, r: RegionId) -> FormulaId {
        self.atom(AtomKind::InRegion {
            pos: PosRef::Relay,
            region: r,
        })
    }
    pub fn not(&mut self, f: FormulaId) -> FormulaId {
        self.node(FormulaKind::Not(f))
    }
    pub fn and(&mut self, fs: Vec<FormulaId>) -> FormulaId {
        self.node(FormulaKind::And(fs))
    }
    pub fn or(&mut self, fs: Vec<FormulaId>) -> FormulaId {
        self.node(FormulaKind::Or(fs))
    }
    pub fn ev(&mut self, iv: Interval, body: FormulaId) -> FormulaId {
        self.node(FormulaKind::Eventually { interval: iv, body })
    }
    pub fn al(&mut self, iv: Interval, body: FormulaId) -> FormulaId {
        self.node(FormulaKind::Always { interval: iv, body })
    }
    pub fn until(&mut self, lhs: FormulaId, rhs: FormulaId, iv: Interval) -> FormulaId {
        self.node(FormulaKind::Until {
            lhs,
            rhs,
            interval: iv,
        })
    }
    pub fn dist(&mut self, e: usize, eta: f64, axes: Vec<usize>) -> FormulaId {
        self.atom(AtomKind::Dist {
            a: PosRef::Relay,
            b: PosRef::Est(ExplorerId::from_index(e)),
            axes,
            cmp: Cmp::Le,
            bound: eta,
        })
    }
    pub fn spec(&mut self, name: &str, root: FormulaId) {
        self.m.specs.push(Spec {
            name: sp(name.into()),
            root,
            span: Span::default(),
        });
    }
}

/// `G` over all of time.
pub fn always() -> Interval {
    Interval {
        lo: 0,
        hi: Bound::Unbounded,
    }
}

/// Predicted estimates, `[explorer][q]`.
pub type Estimates = Vec<Vec<DVector<f64>>>;

/// The paper's mission (Section V, Scenario I) with `q` explorers: a 3-D double-integrator relay
/// (inputs ±5), explorers with 2-D double-integrator models and 3-D outputs (explorer i starts
/// at the paper's start of i mod 3, pulled 2% per group of three towards the goal, and its
/// estimate drifts a quarter of the way to the goal over the horizon), and
/// φ = ⋀ᵢ G F[0, nᵢ] ‖y₀ − ŷᵢ‖ ≤ η ∧ G F[0, c] (y₀ ∈ G₁ ∨ y₀ ∈ G₂) ∧ G (y₀ ∈ D).
/// Returns the mission with Ā₀, B̄₀ and the estimates over `n` + 1 samples (explorers at rest).
pub fn paper(q: usize, n: usize, c: u32) -> (Mission, DMatrix<f64>, DMatrix<f64>, Estimates) {
    let (model, ad, bd) = double_integrator(3, 1.0);
    let mut r = relay(model, 5.0);
    r.x0 = DVector::from_column_slice(&[-25.0, -150.0, 5.0, 0.0, 0.0, 0.0]);
    let mut m = Mission {
        relay: Some(r),
        ..Mission::default()
    };
    let (em, _, _) = double_integrator(2, 1.0);
    let mut em = em;
    em.outputs = names("e", 3);
    em.c = DMatrix::from_row_slice(3, 4, &[1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 0., 0.]);
    m.models.push(em);
    let starts = [[-100.0, -100.0], [100.0, 150.0], [150.0, -150.0]];
    let mut est = Vec::new();
    for i in 0..q {
        let s = starts[i % 3];
        let shrink = 1.0 - 0.02 * (i / 3) as f64;
        let s = [s[0] * shrink, s[1] * shrink];
        m.explorers.push(Explorer {
            name: sp(format!("e{i}")),
            model: ModelId(0),
            x0: DVector::from_column_slice(&[s[0], s[1], 0.0, 0.0]),
            dbar: sp(0.04),
            plant: Plant::Linear,
            span: Span::default(),
        });
        est.push(
            (0..=n)
                .map(|k| {
                    let f = 1.0 - k as f64 / (4.0 * n as f64);
                    DVector::from_column_slice(&[s[0] * f, s[1] * f, 0.0])
                })
                .collect(),
        );
    }
    let mut b = Build { m: &mut m };
    let g1 = b.boxr("G1", &[-60.0, -60.0, 0.0], &[-40.0, -40.0, 10.0]);
    let g2 = b.boxr("G2", &[40.0, 40.0, 0.0], &[60.0, 60.0, 10.0]);
    let d = b.boxr("D", &[-200.0, -200.0, 0.0], &[200.0, 200.0, 20.0]);
    let mut conj = Vec::new();
    for i in 0..q {
        let a = b.dist(i, 8.0, vec![0, 1, 2]);
        let f = b.ev(Interval::bounded(0, 15 + (i % 3) as u32), a);
        conj.push(b.al(always(), f));
    }
    let (a1, a2) = (b.inr(g1), b.inr(g2));
    let o = b.or(vec![a1, a2]);
    let f = b.ev(Interval::bounded(0, c), o);
    conj.push(b.al(always(), f));
    let ad_ = b.inr(d);
    conj.push(b.al(always(), ad_));
    let root = b.and(conj);
    b.spec("phi", root);
    (m, ad, bd, est)
}

/// History at ℓ = 0 for [`paper`]: the relay starts in D, away from the stations and explorers.
pub fn paper_history(m: &Mission) -> Vec<Vec<bool>> {
    m.formulas
        .atoms()
        .iter()
        .map(|a| {
            let in_d = matches!(&a.kind, AtomKind::InRegion { region, .. }
                if m.regions[region.index()].name.value == "D");
            vec![in_d]
        })
        .collect()
}
