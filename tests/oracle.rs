//! A correctness oracle for `mtlc::solve::solve` that shares no code with the solver.
//!
//! The oracle is written here: a dense two-phase simplex with Bland's rule ([`lp`]), exhaustive
//! enumeration of the binaries, and for cones and quadratic objectives Kelley's cutting planes
//! on that simplex (every cut `w·xs ≤ t` with ‖w‖ = 1, or a tangent of the convex quadratic, is
//! valid everywhere, so the cut LP's optimum is a certified lower bound and its point converges
//! to a feasible one). Only the model types of `mtlc::milp` (and, for the shipped specs, the
//! `mtlc emit` path that builds the model) are shared with the crate.
//!
//! Checked: 300+ random MILPs (infeasible and unbounded ones, equality rows, free and
//! half-bounded variables, negative bounds, constants in rows and objective) by full
//! enumeration; 100+ random MISOCPs (cones whose vectors involve binaries, convex quadratic
//! objectives, infeasible ones) by full enumeration with Kelley's method per assignment; and
//! every spec of every file in `specs/` at the longest horizon whose model has at most
//! [`SPEC_MAX_BINARIES`] binaries, by a depth-first enumeration pruned only where the
//! independent LP proves a subtree infeasible or no better than the best assignment found.
//! Each solver answer must match in status, agree in objective, and come with a point that
//! passes this file's own feasibility check.

use mtlc::milp::{LinExpr, Model, Role, RowOrigin, Sense, VarId, VarKind};
use mtlc::solve::{Settings, Status, solve};

/// A dense LP solver: minimise c·x + c0 over rows (≤ or =) and bounds (possibly infinite).
mod lp {
    /// Reduced-cost tolerance.
    const EPS: f64 = 1e-9;
    /// Smallest pivot element the ratio test accepts.
    const PIVOT_TOL: f64 = 1e-7;
    /// Pivot limit (Bland's rule terminates; this only guards against a bug).
    const MAX_PIVOTS: usize = 200_000;

    /// The answer of [`solve`].
    #[derive(Clone, Debug, PartialEq)]
    pub enum Answer {
        Optimal { x: Vec<f64>, objective: f64 },
        Infeasible,
        Unbounded,
    }

    /// A linear program over `lo ≤ x ≤ hi`.
    #[derive(Clone, Debug)]
    pub struct Lp {
        pub c: Vec<f64>,
        pub c0: f64,
        /// (coefficients, is equality, right-hand side).
        pub rows: Vec<(Vec<f64>, bool, f64)>,
        pub lo: Vec<f64>,
        pub hi: Vec<f64>,
    }

    enum Std {
        Optimal(Vec<f64>),
        Infeasible,
        Unbounded,
    }

    /// A dense tableau: `m` constraint rows and the reduced-cost row last, `w` columns (the
    /// right-hand side last). `orig` is the tableau of the original data (identity basis of
    /// slacks and artificial variables), from which [`Tableau::reinvert`] recomputes it.
    struct Tableau {
        t: Vec<f64>,
        orig: Vec<f64>,
        w: usize,
        m: usize,
        basis: Vec<usize>,
    }

    /// Pivots between two recomputations of the tableau from the original data.
    const REINVERT_EVERY: usize = 50;

    impl Tableau {
        fn at(&self, i: usize, j: usize) -> f64 {
            self.t[i * self.w + j]
        }

        fn pivot(&mut self, r: usize, col: usize) {
            let w = self.w;
            let p = self.t[r * w + col];
            for v in &mut self.t[r * w..(r + 1) * w] {
                *v /= p;
            }
            let pivot_row: Vec<f64> = self.t[r * w..(r + 1) * w].to_vec();
            for i in 0..=self.m {
                if i == r {
                    continue;
                }
                let f = self.t[i * w + col];
                if f != 0.0 {
                    for (v, q) in self.t[i * w..(i + 1) * w].iter_mut().zip(&pivot_row) {
                        *v -= f * q;
                    }
                    self.t[i * w + col] = 0.0;
                }
            }
            self.basis[r] = col;
        }

        /// Recomputes the tableau of the current basis and the reduced costs of `cost` from
        /// the original data (Gauss–Jordan with partial pivoting), discarding the rounding
        /// error the pivots accumulated.
        fn reinvert(&mut self, cost: &[f64]) {
            let (w, m) = (self.w, self.m);
            self.t[..m * w].copy_from_slice(&self.orig[..m * w]);
            self.t[m * w..].copy_from_slice(cost);
            let cols = self.basis.clone();
            let mut done = vec![false; m];
            for col in cols {
                let r = (0..m)
                    .filter(|&i| !done[i])
                    .max_by(|&p, &q| self.at(p, col).abs().total_cmp(&self.at(q, col).abs()))
                    .filter(|&r| self.at(r, col).abs() > 1e-12)
                    .unwrap_or_else(|| panic!("oracle simplex: singular basis"));
                self.pivot(r, col);
                done[r] = true;
            }
        }

        /// Bland's rule on the columns `< allowed`: the lowest-index column with a negative
        /// reduced cost enters; the ratio test's ties go to the lowest basic index.
        /// `false` when unbounded.
        fn optimise(&mut self, allowed: usize, cost: &[f64]) -> bool {
            let (w, m) = (self.w, self.m);
            for k in 0..MAX_PIVOTS {
                if k % REINVERT_EVERY == 0 {
                    self.reinvert(cost);
                }
                let Some(col) = (0..allowed).find(|&j| self.at(m, j) < -EPS) else {
                    self.reinvert(cost);
                    if (0..allowed).any(|j| self.at(m, j) < -EPS) {
                        continue;
                    }
                    return true;
                };
                let mut best: Option<(f64, usize)> = None;
                for i in 0..m {
                    let a = self.at(i, col);
                    if a > PIVOT_TOL {
                        let ratio = self.at(i, w - 1).max(0.0) / a;
                        let better = match best {
                            None => true,
                            Some((r, k)) => {
                                ratio < r - 1e-12 * r.abs().max(1.0)
                                    || (ratio <= r + 1e-12 * r.abs().max(1.0)
                                        && self.basis[i] < self.basis[k])
                            }
                        };
                        if better {
                            best = Some((ratio, i));
                        }
                    }
                }
                let Some((_, r)) = best else {
                    return false;
                };
                self.pivot(r, col);
            }
            panic!("oracle simplex: no termination after {MAX_PIVOTS} pivots");
        }
    }

    /// min c·y, A y = b (b ≥ 0), y ≥ 0. Rows flagged `slack` have a column of their own that
    /// is the identity there and may start the basis; the others get artificial variables.
    fn standard(a: &[Vec<f64>], b: &[f64], c: &[f64], slack: &[Option<usize>]) -> Std {
        let (m, n) = (a.len(), c.len());
        let artificial: Vec<usize> = (0..m).filter(|&i| slack[i].is_none()).collect();
        let w = n + artificial.len() + 1;
        let mut orig = vec![0.0; m * w];
        let mut basis = vec![0; m];
        for i in 0..m {
            orig[i * w..i * w + n].copy_from_slice(&a[i]);
            orig[i * w + w - 1] = b[i];
            if let Some(s) = slack[i] {
                basis[i] = s;
            }
        }
        for (k, &i) in artificial.iter().enumerate() {
            orig[i * w + n + k] = 1.0;
            basis[i] = n + k;
        }
        let mut tab = Tableau {
            t: vec![0.0; (m + 1) * w],
            orig,
            w,
            m,
            basis,
        };
        // Phase I: minimise the sum of the artificial variables.
        let mut cost = vec![0.0; w];
        if !artificial.is_empty() {
            cost[n..n + artificial.len()].fill(1.0);
            tab.optimise(n + artificial.len(), &cost);
            let scale = 1.0 + b.iter().map(|v| v.abs()).fold(0.0, f64::max);
            if -tab.at(m, w - 1) > 1e-11 * scale {
                return Std::Infeasible;
            }
            // Drive the artificial variables out of the basis where a real column can replace
            // them; a row where none can is redundant (zero in every real column) and stays.
            for i in 0..m {
                if tab.basis[i] >= n {
                    let col = (0..n)
                        .filter(|&j| tab.at(i, j).abs() > 1e-7)
                        .max_by(|&p, &q| tab.at(i, p).abs().total_cmp(&tab.at(i, q).abs()));
                    if let Some(col) = col {
                        tab.pivot(i, col);
                    }
                }
            }
        }
        // Phase II: the true costs; the artificial columns may not enter.
        cost.fill(0.0);
        cost[..n].copy_from_slice(c);
        if !tab.optimise(n, &cost) {
            return Std::Unbounded;
        }
        let mut y = vec![0.0; n];
        for i in 0..m {
            if tab.basis[i] < n {
                y[tab.basis[i]] = tab.at(i, w - 1);
            }
        }
        Std::Optimal(y)
    }

    /// Solves `lp`. Each x is written as lo + y, hi − y or y⁺ − y⁻ with y ≥ 0; finite ranges
    /// add a row y ≤ hi − lo. The point found is checked against the original rows and bounds.
    pub fn solve(lp: &Lp) -> Answer {
        let n = lp.c.len();
        // x_j = shift_j + Σ sign·y_k over its columns.
        let mut shift = vec![0.0; n];
        let mut cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
        let mut ny = 0;
        let mut ranges = Vec::new();
        for j in 0..n {
            let (lo, hi) = (lp.lo[j], lp.hi[j]);
            if lo.is_finite() {
                shift[j] = lo;
                cols[j].push((ny, 1.0));
                if hi.is_finite() {
                    ranges.push((ny, hi - lo));
                }
                ny += 1;
            } else if hi.is_finite() {
                shift[j] = hi;
                cols[j].push((ny, -1.0));
                ny += 1;
            } else {
                cols[j].push((ny, 1.0));
                cols[j].push((ny + 1, -1.0));
                ny += 2;
            }
        }
        let n_le = lp.rows.iter().filter(|r| !r.1).count() + ranges.len();
        let width = ny + n_le;
        let mut a = Vec::new();
        let mut b = Vec::new();
        let mut slack = Vec::new();
        let mut next_slack = ny;
        let mut push = |mut row: Vec<f64>, eq: bool, mut rhs: f64| {
            let s = (!eq).then(|| {
                row[next_slack] = 1.0;
                next_slack += 1;
                next_slack - 1
            });
            let flip = rhs < 0.0;
            if flip {
                row.iter_mut().for_each(|v| *v = -*v);
                rhs = -rhs;
            }
            a.push(row);
            b.push(rhs);
            slack.push(if flip { None } else { s });
        };
        for (coef, eq, rhs) in &lp.rows {
            let mut row = vec![0.0; width];
            let mut r = *rhs;
            for j in 0..n {
                if coef[j] != 0.0 {
                    r -= coef[j] * shift[j];
                    for &(k, s) in &cols[j] {
                        row[k] += coef[j] * s;
                    }
                }
            }
            push(row, *eq, r);
        }
        for &(k, range) in &ranges {
            let mut row = vec![0.0; width];
            row[k] = 1.0;
            push(row, false, range);
        }
        let mut c = vec![0.0; width];
        for (cj, col) in lp.c.iter().zip(&cols) {
            for &(k, s) in col {
                c[k] += cj * s;
            }
        }
        match standard(&a, &b, &c, &slack) {
            Std::Infeasible => Answer::Infeasible,
            Std::Unbounded => Answer::Unbounded,
            Std::Optimal(y) => {
                let x: Vec<f64> = (0..n)
                    .map(|j| shift[j] + cols[j].iter().map(|&(k, s)| s * y[k]).sum::<f64>())
                    .collect();
                check(lp, &x);
                let objective = lp.c0 + lp.c.iter().zip(&x).map(|(c, v)| c * v).sum::<f64>();
                Answer::Optimal { x, objective }
            }
        }
    }

    /// The oracle's own point must satisfy its LP: otherwise the oracle is not to be trusted.
    fn check(lp: &Lp, x: &[f64]) {
        for (j, &v) in x.iter().enumerate() {
            let tol = 1e-6 * (1.0 + v.abs());
            assert!(
                v >= lp.lo[j] - tol && v <= lp.hi[j] + tol,
                "oracle simplex: bound {j} violated ({v} not in [{}, {}])",
                lp.lo[j],
                lp.hi[j]
            );
        }
        for (i, (coef, eq, rhs)) in lp.rows.iter().enumerate() {
            let lhs: f64 = coef.iter().zip(x).map(|(c, v)| c * v).sum();
            let scale: f64 = 1.0 + coef.iter().zip(x).map(|(c, v)| (c * v).abs()).sum::<f64>();
            let tol = 1e-7 * (scale + rhs.abs());
            let ok = if *eq {
                (lhs - rhs).abs() <= tol
            } else {
                lhs <= rhs + tol
            };
            assert!(ok, "oracle simplex: row {i} violated ({lhs} vs {rhs})");
        }
    }
}

use lp::{Answer, Lp};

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
    fn int(&mut self, lo: i64, hi: i64) -> i64 {
        lo + (self.next() % ((hi - lo + 1) as u64)) as i64
    }
    fn coin(&mut self, p: f64) -> bool {
        self.unit() < p
    }
}

/// The true answer of a model: its optimum, or that it has none.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Truth {
    Optimal(f64),
    Infeasible,
    Unbounded,
}

/// The LP of `m`'s rows, bounds and linear objective, the k-th binary's bounds intersected with
/// `bin_bounds[k]` ((v, v) fixes it, (0, 1) relaxes it); cones and the quadratic objective are
/// left to the caller.
fn lp_of(m: &Model, bin_bounds: &[(f64, f64)]) -> Lp {
    let n = m.vars.len();
    let dense = |e: &LinExpr| {
        let mut row = vec![0.0; n];
        for &(v, c) in e.terms() {
            row[v.index()] += c;
        }
        row
    };
    let mut lo: Vec<f64> = m.vars.iter().map(|v| v.lo).collect();
    let mut hi: Vec<f64> = m.vars.iter().map(|v| v.hi).collect();
    let mut k = 0;
    for (j, v) in m.vars.iter().enumerate() {
        if v.kind == VarKind::Binary {
            lo[j] = lo[j].max(bin_bounds[k].0);
            hi[j] = hi[j].min(bin_bounds[k].1);
            k += 1;
        }
    }
    Lp {
        c: dense(&m.objective.linear),
        c0: m.objective.linear.constant_part(),
        rows: m
            .rows
            .iter()
            .map(|r| {
                (
                    dense(&r.expr),
                    r.sense == Sense::Eq,
                    r.rhs - r.expr.constant_part(),
                )
            })
            .collect(),
        lo,
        hi,
    }
}

fn eval(e: &LinExpr, x: &[f64]) -> f64 {
    e.constant_part()
        + e.terms()
            .iter()
            .map(|&(v, c)| c * x[v.index()])
            .sum::<f64>()
}

fn objective_at(m: &Model, x: &[f64]) -> f64 {
    eval(&m.objective.linear, x)
        + m.objective
            .quadratic
            .iter()
            .map(|&(a, b, q)| q * x[a.index()] * x[b.index()])
            .sum::<f64>()
}

/// The first constraint `x` violates by more than `tol` (relative to the row's magnitude).
fn violation(m: &Model, x: &[f64], tol: f64) -> Option<String> {
    if x.len() != m.vars.len() {
        return Some(format!("point has {} of {} entries", x.len(), m.vars.len()));
    }
    for (v, &xv) in m.vars.iter().zip(x) {
        let t = tol * (1.0 + xv.abs());
        if !(xv >= v.lo - t && xv <= v.hi + t) {
            return Some(format!("{} = {xv} outside [{}, {}]", v.name, v.lo, v.hi));
        }
        if v.kind == VarKind::Binary && (xv - xv.round()).abs() > 1e-5 {
            return Some(format!("binary {} = {xv}", v.name));
        }
    }
    for r in &m.rows {
        let lhs = eval(&r.expr, x);
        let scale = 1.0
            + r.expr
                .terms()
                .iter()
                .map(|&(v, c)| (c * x[v.index()]).abs())
                .sum::<f64>()
            + r.rhs.abs();
        let ok = match r.sense {
            Sense::Le => lhs <= r.rhs + tol * scale,
            Sense::Eq => (lhs - r.rhs).abs() <= tol * scale,
        };
        if !ok {
            return Some(format!("row {}: {lhs} vs {}", r.name, r.rhs));
        }
    }
    for c in &m.cones {
        let norm = c.xs.iter().map(|e| eval(e, x).powi(2)).sum::<f64>().sqrt();
        let t = eval(&c.t, x);
        if norm > t + tol * (1.0 + t.abs()) {
            return Some(format!("cone {}: ‖·‖ = {norm} > {t}", c.name));
        }
    }
    None
}

fn bits_of(nb: usize, bits: u64) -> Vec<(f64, f64)> {
    (0..nb)
        .map(|k| {
            let v = ((bits >> k) & 1) as f64;
            (v, v)
        })
        .collect()
}

fn better(best: Truth, v: Truth) -> Truth {
    match (best, v) {
        (Truth::Unbounded, _) | (_, Truth::Unbounded) => Truth::Unbounded,
        (Truth::Infeasible, v) | (v, Truth::Infeasible) => v,
        (Truth::Optimal(a), Truth::Optimal(b)) => Truth::Optimal(a.min(b)),
    }
}

/// The optimum over every assignment of the binaries of a linear model (full enumeration).
fn enumerate_linear(m: &Model) -> Truth {
    assert!(m.is_linear());
    let nb = m.n_binaries();
    let mut best = Truth::Infeasible;
    for bits in 0..(1u64 << nb) {
        let v = match lp::solve(&lp_of(m, &bits_of(nb, bits))) {
            Answer::Optimal { objective, .. } => Truth::Optimal(objective),
            Answer::Infeasible => Truth::Infeasible,
            Answer::Unbounded => Truth::Unbounded,
        };
        best = better(best, v);
    }
    best
}

/// The cut `w·xs(x) ≤ t(x)` of cone `c` (valid wherever ‖xs‖ ≤ t when ‖w‖ ≤ 1), as a row
/// over the model's variables (`width` entries) and its right-hand side.
fn cone_cut(c: &mtlc::milp::Cone, w: &[f64], width: usize) -> (Vec<f64>, f64) {
    let mut row = vec![0.0; width];
    let mut rhs = c.t.constant_part();
    for (e, wi) in c.xs.iter().zip(w) {
        rhs -= wi * e.constant_part();
        for &(v, a) in e.terms() {
            row[v.index()] += wi * a;
        }
    }
    for &(v, a) in c.t.terms() {
        row[v.index()] -= a;
    }
    (row, rhs)
}

/// Violation (relative) below which Kelley's method stops: well above the LP's accuracy, so a
/// cut is never re-added for rounding alone.
const KELLEY_TOL: f64 = 1e-7;

/// Kelley's cutting planes for one assignment of the binaries of a model with cones and/or a
/// convex quadratic objective, over bounded variables: the LP of the rows, started with the
/// cuts of the directions ±eᵢ and (±1, …, ±1)/√k of every cone, then a tangent cut per
/// violated cone (w = xs/‖xs‖ at the LP point) and for the quadratic objective (its epigraph
/// variable s, appended last) until no constraint is violated by more than
/// [`KELLEY_TOL`] (relative). The LP optimum is a lower bound throughout, and at the end its
/// point is feasible to that tolerance.
fn kelley(m: &Model, bins: &[(f64, f64)]) -> Truth {
    let n = m.vars.len();
    let quad = !m.objective.quadratic.is_empty();
    let width = n + usize::from(quad);
    let mut lp = lp_of(m, bins);
    for j in 0..n {
        assert!(
            lp.lo[j].is_finite() && lp.hi[j].is_finite(),
            "Kelley's method needs bounded variables"
        );
    }
    if quad {
        lp.c.push(1.0);
        lp.lo.push(0.0);
        lp.hi.push(f64::INFINITY);
        for row in &mut lp.rows {
            row.0.push(0.0);
        }
    }
    for c in &m.cones {
        let k = c.xs.len();
        let mut dirs = Vec::new();
        for i in 0..k {
            for sign in [1.0, -1.0] {
                let mut w = vec![0.0; k];
                w[i] = sign;
                dirs.push(w);
            }
        }
        for signs in 0..(1u32 << k) {
            let r = 1.0 / (k as f64).sqrt();
            dirs.push(
                (0..k)
                    .map(|i| if signs >> i & 1 == 1 { -r } else { r })
                    .collect(),
            );
        }
        for w in dirs {
            let (row, rhs) = cone_cut(c, &w, width);
            lp.rows.push((row, false, rhs));
        }
    }
    for _ in 0..2000 {
        let (x, objective) = match lp::solve(&lp) {
            Answer::Optimal { x, objective } => (x, objective),
            Answer::Infeasible => return Truth::Infeasible,
            Answer::Unbounded => panic!("Kelley: unbounded outer approximation"),
        };
        let mut added = false;
        for c in &m.cones {
            let u: Vec<f64> = c.xs.iter().map(|e| eval(e, &x)).collect();
            let norm = u.iter().map(|v| v * v).sum::<f64>().sqrt();
            let t = eval(&c.t, &x);
            if norm > t + KELLEY_TOL * (1.0 + t.abs()) {
                let w: Vec<f64> = u.iter().map(|ui| ui / norm).collect();
                let (row, rhs) = cone_cut(c, &w, width);
                lp.rows.push((row, false, rhs));
                added = true;
            }
        }
        if quad {
            let s = x[n];
            let f = objective_at(m, &x) - eval(&m.objective.linear, &x);
            if f > s + KELLEY_TOL * (1.0 + f.abs()) {
                // f(x*) + ∇f(x*)·(x − x*) ≤ s, i.e. ∇f·x − s ≤ ∇f·x* − f(x*).
                let mut row = vec![0.0; width];
                for &(a, b, q) in &m.objective.quadratic {
                    row[a.index()] += q * x[b.index()];
                    row[b.index()] += q * x[a.index()];
                }
                let rhs = row.iter().zip(&x).map(|(g, v)| g * v).sum::<f64>() - f;
                row[n] = -1.0;
                lp.rows.push((row, false, rhs));
                added = true;
            }
        }
        if !added {
            return Truth::Optimal(objective);
        }
    }
    panic!("Kelley: no convergence in 2000 rounds");
}

/// The optimum over every assignment of the binaries of a conic or quadratic model.
fn enumerate_convex(m: &Model) -> Truth {
    let nb = m.n_binaries();
    (0..(1u64 << nb)).fold(Truth::Infeasible, |best, bits| {
        better(best, kelley(m, &bits_of(nb, bits)))
    })
}

/// The optimum of a linear model by depth-first enumeration of its binaries, each subtree
/// pruned only when the LP with those binaries fixed (the rest relaxed to [0, 1]) is
/// infeasible or no better than the best complete assignment found; a relaxation whose
/// binaries come out integral is re-solved with them fixed, which settles the subtree.
fn enumerate_pruned(m: &Model) -> (Truth, u64) {
    let nb = m.n_binaries();
    let bin_index: Vec<usize> = (0..m.vars.len())
        .filter(|&j| m.vars[j].kind == VarKind::Binary)
        .collect();
    let mut best = Truth::Infeasible;
    let mut lps = 0;
    let mut stack = vec![vec![(0.0, 1.0); nb]];
    while let Some(bounds) = stack.pop() {
        lps += 1;
        let (x, objective) = match lp::solve(&lp_of(m, &bounds)) {
            Answer::Infeasible => continue,
            Answer::Unbounded => {
                // Unbounded with some binaries relaxed says nothing yet: try every
                // completion of the free ones (at the leaves the answer is final).
                match bounds.iter().position(|b| b.0 != b.1) {
                    None => return (Truth::Unbounded, lps),
                    Some(k) => {
                        for v in [1.0, 0.0] {
                            let mut child = bounds.clone();
                            child[k] = (v, v);
                            stack.push(child);
                        }
                        continue;
                    }
                }
            }
            Answer::Optimal { x, objective } => (x, objective),
        };
        if let Truth::Optimal(b) = best
            && objective >= b - 1e-9 * b.abs().max(1.0)
        {
            continue;
        }
        let frac = bin_index
            .iter()
            .position(|&j| (x[j] - x[j].round()).abs() > 1e-9);
        match frac {
            None if bounds.iter().all(|b| b.0 == b.1) => {
                best = better(best, Truth::Optimal(objective))
            }
            None => {
                let fixed = bin_index
                    .iter()
                    .map(|&j| (x[j].round(), x[j].round()))
                    .collect();
                stack.push(fixed);
            }
            Some(k) => {
                let up = x[bin_index[k]] >= 0.5;
                for v in if up { [0.0, 1.0] } else { [1.0, 0.0] } {
                    let mut child = bounds.clone();
                    child[k] = (v, v);
                    stack.push(child);
                }
            }
        }
    }
    (best, lps)
}

fn exact() -> Settings {
    Settings {
        abs_gap: 1e-9,
        rel_gap: 1e-9,
        ..Settings::default()
    }
}

/// Solves `m` with the built-in solver and compares with `truth`; the disagreement, if any.
fn compare(m: &Model, truth: Truth, tol: f64) -> Option<String> {
    compare_with(m, truth, tol, &exact())
}

fn compare_with(m: &Model, truth: Truth, tol: f64, settings: &Settings) -> Option<String> {
    let out = solve(m, settings, None);
    match truth {
        Truth::Optimal(best) => {
            if out.status != Status::Optimal {
                return Some(format!("optimum {best}, solver says `{}`", out.status));
            }
            let Some(x) = out.x.as_deref() else {
                return Some("optimal without a point".into());
            };
            if let Some(v) = violation(m, x, 1e-6) {
                return Some(format!("solver's point infeasible: {v}"));
            }
            let at = objective_at(m, x);
            let scale = best.abs().max(1.0);
            if (at - out.objective).abs() > tol * scale {
                return Some(format!(
                    "solver reports {} but its point has objective {at}",
                    out.objective
                ));
            }
            if (out.objective - best).abs() > tol * scale {
                return Some(format!("solver {} vs oracle {best}", out.objective));
            }
            None
        }
        Truth::Infeasible | Truth::Unbounded => {
            let want = if truth == Truth::Infeasible {
                Status::Infeasible
            } else {
                Status::Unbounded
            };
            (out.status != want).then(|| {
                format!(
                    "{truth:?}, solver says `{}` (objective {})",
                    out.status, out.objective
                )
            })
        }
    }
}

fn origin() -> RowOrigin {
    RowOrigin {
        role: Role::Predicate,
        node: None,
        time: None,
    }
}

/// Bounds of a continuous variable of a random MILP: boxed (often negative, sometimes
/// fixed), half-bounded or free.
fn random_bounds(rng: &mut Rng) -> (f64, f64) {
    let a = rng.int(-6, 3) as f64;
    match rng.int(0, 5) {
        0..=2 => (a, a + rng.int(0, 6) as f64),
        3 => (a, f64::INFINITY),
        4 => (f64::NEG_INFINITY, a),
        _ => (f64::NEG_INFINITY, f64::INFINITY),
    }
}

/// A random MILP: `nb` binaries, 1–4 continuous variables, rows drawn around a random
/// reference point (some infeasible), integer data.
fn random_milp(rng: &mut Rng, nb: usize) -> Model {
    let mut m = Model::new();
    let nc = rng.int(1, 4) as usize;
    for i in 0..nb {
        m.add_var(format!("z{i}"), VarKind::Binary, 0.0, 1.0);
    }
    for i in 0..nc {
        let (lo, hi) = random_bounds(rng);
        m.add_var(format!("x{i}"), VarKind::Continuous, lo, hi);
    }
    add_random_rows(rng, &mut m, nb, nc, nb + nc + 1);
    let mut obj = LinExpr::constant(rng.int(-3, 3) as f64);
    for j in 0..nb + nc {
        if rng.coin(0.8) {
            obj.add_term(VarId(j as u32), rng.int(-5, 5) as f64);
        }
    }
    m.objective.linear = obj;
    m
}

/// Random rows over the first `nb` binaries and the `nc` continuous variables after them:
/// ≤ rows with a slack (sometimes negative) at a reference point, equality rows through it;
/// 1 to `max_rows` rows.
fn add_random_rows(rng: &mut Rng, m: &mut Model, nb: usize, nc: usize, max_rows: usize) {
    let reference: Vec<f64> = (0..nb + nc)
        .map(|j| {
            let v = &m.vars[j];
            if v.kind == VarKind::Binary {
                rng.int(0, 1) as f64
            } else {
                let lo = if v.lo.is_finite() { v.lo } else { -4.0 };
                let hi = if v.hi.is_finite() { v.hi } else { lo + 8.0 };
                (lo + (hi - lo) * rng.unit()).round().clamp(v.lo, v.hi)
            }
        })
        .collect();
    let n_rows = rng.int(1, max_rows as i64);
    for r in 0..n_rows {
        let mut terms = Vec::new();
        for j in 0..nb + nc {
            if rng.coin(0.5) {
                terms.push((VarId(j as u32), rng.int(-4, 4) as f64));
            }
        }
        let constant = if rng.coin(0.2) {
            rng.int(-2, 2) as f64
        } else {
            0.0
        };
        let expr = LinExpr::from_terms(terms, constant);
        let at_ref = eval(&expr, &reference);
        if rng.coin(0.2) {
            let off = if rng.coin(0.15) { 1.0 } else { 0.0 };
            m.add_row(format!("e{r}"), origin(), expr, Sense::Eq, at_ref + off);
        } else {
            let rhs = at_ref + rng.int(-2, 3) as f64;
            m.add_row(format!("r{r}"), origin(), expr, Sense::Le, rhs);
        }
    }
}

/// A random MISOCP: `nb` binaries, 2–3 boxed continuous variables, random rows, a distance
/// cone ‖x − p(z)‖ ≤ t with t in the objective and a ball ‖x‖ ≤ r(z) (some infeasible), and
/// sometimes a convex diagonal quadratic objective. The ball's radius is 1.3 plus an integer,
/// so that it is never tangent to the integer rows and bounds: a feasible set reduced to a
/// point of tangency would let points feasible to a tolerance ε gain O(√ε) in objective.
fn random_misocp(rng: &mut Rng, nb: usize) -> Model {
    let mut m = Model::new();
    let nc = rng.int(2, 3) as usize;
    let z: Vec<VarId> = (0..nb)
        .map(|i| m.add_var(format!("z{i}"), VarKind::Binary, 0.0, 1.0))
        .collect();
    let x: Vec<VarId> = (0..nc)
        .map(|i| {
            let lo = rng.int(-4, 1) as f64;
            let hi = lo + rng.int(2, 6) as f64;
            m.add_var(format!("x{i}"), VarKind::Continuous, lo, hi)
        })
        .collect();
    add_random_rows(rng, &mut m, nb, nc, 2);
    let t = m.add_var("t", VarKind::Continuous, 0.0, 60.0);
    let xs = x
        .iter()
        .map(|&v| {
            let zk = z[rng.int(0, nb as i64 - 1) as usize];
            LinExpr::from_terms(
                [(v, 1.0), (zk, rng.int(-3, 3) as f64)],
                rng.int(-2, 2) as f64,
            )
        })
        .collect();
    m.add_cone("dist", origin(), LinExpr::term(t, 1.0), xs);
    let radius = LinExpr::from_terms(
        [(z[rng.int(0, nb as i64 - 1) as usize], rng.int(0, 4) as f64)],
        1.3 + rng.int(0, 4) as f64,
    );
    let ball = x.iter().map(|&v| LinExpr::term(v, 1.0)).collect();
    m.add_cone("ball", origin(), radius, ball);
    let mut obj = LinExpr::term(t, rng.int(1, 4) as f64);
    for &v in z.iter().chain(&x) {
        obj.add_term(v, rng.int(-4, 4) as f64);
    }
    m.objective.linear = obj;
    if rng.coin(0.5) {
        for &v in &x {
            m.objective
                .quadratic
                .push((v, v, 0.25 * rng.int(1, 8) as f64));
        }
    }
    m
}

#[test]
fn random_milps_match_enumeration() {
    let mut rng = Rng(0x5DEE_CE66_D1CE_4E5B);
    let mut counts = [0usize; 3];
    let mut failures = Vec::new();
    for i in 0..320 {
        let nb = rng.int(0, 6) as usize;
        let m = random_milp(&mut rng, nb);
        let truth = enumerate_linear(&m);
        counts[match truth {
            Truth::Optimal(_) => 0,
            Truth::Infeasible => 1,
            Truth::Unbounded => 2,
        }] += 1;
        if let Some(why) = compare(&m, truth, 1e-6) {
            failures.push(format!("MILP {i} ({nb} binaries): {why}"));
        }
        let lifted = Settings {
            lift_rows: true,
            ..exact()
        };
        if let Some(why) = compare_with(&m, truth, 1e-6, &lifted) {
            failures.push(format!("MILP {i} ({nb} binaries), rows lifted: {why}"));
        }
    }
    eprintln!(
        "random MILPs: {} optimal, {} infeasible, {} unbounded",
        counts[0], counts[1], counts[2]
    );
    assert!(
        counts[0] >= 150 && counts[1] >= 20 && counts[2] >= 20,
        "{counts:?}"
    );
    assert!(
        failures.is_empty(),
        "{} disagreements:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn random_misocps_match_enumeration() {
    let mut rng = Rng(0x2545_F491_4F6C_DD1D);
    let mut counts = [0usize; 2];
    let mut failures = Vec::new();
    for i in 0..110 {
        let nb = rng.int(1, 5) as usize;
        let m = random_misocp(&mut rng, nb);
        let truth = enumerate_convex(&m);
        counts[usize::from(truth == Truth::Infeasible)] += 1;
        if let Some(why) = compare(&m, truth, 1e-5) {
            failures.push(format!("MISOCP {i} ({nb} binaries): {why}"));
        }
    }
    eprintln!(
        "random MISOCPs: {} optimal, {} infeasible",
        counts[0], counts[1]
    );
    assert!(counts[0] >= 60 && counts[1] >= 10, "{counts:?}");
    assert!(
        failures.is_empty(),
        "{} disagreements:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// The spec models checked have at most this many binaries.
const SPEC_MAX_BINARIES: usize = 16;

/// Longest horizon tried for a spec.
const SPEC_MAX_HORIZON: u32 = 8;

/// The objectives the specs are checked with: the mission's (default Σ‖u‖₁, which is 0 where a
/// short horizon lets the relay stay put) and the spec's robustness, which makes the binaries
/// decide.
const SPEC_OBJECTIVES: [Option<&str>; 2] = [None, Some("maximize robustness")];

/// The model `mtlc emit FILE --spec NAME -N n [--objective OBJ]` writes.
fn emitted(file: &str, spec: &str, n: u32, objective: Option<&str>) -> Model {
    let mut args: Vec<String> = [file, "--spec", spec, "-N", &n.to_string()]
        .map(str::to_owned)
        .to_vec();
    if let Some(o) = objective {
        args.extend(["--objective".to_owned(), o.to_owned()]);
    }
    let mut err = Vec::new();
    match mtlc::cli::emitted_model(&args, &mut err) {
        Ok(enc) => enc.model,
        Err(e) => panic!("emit {args:?}: {e:?}\n{}", String::from_utf8_lossy(&err)),
    }
}

#[test]
fn every_shipped_spec_matches_enumeration() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/specs");
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .expect("specs/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "mtl"))
        .collect();
    files.sort();
    let (mut checked, mut without_relay) = (0, Vec::new());
    let mut failures = Vec::new();
    for path in &files {
        let file = path.to_str().expect("UTF-8 path");
        let src = std::fs::read_to_string(path).expect("readable spec");
        let mission = mtlc::cli::front(&src).expect("shipped specs lower").mission;
        if mission.relay.is_none() {
            without_relay.push(file.rsplit('/').next().unwrap_or(file).to_owned());
            continue;
        }
        for spec in &mission.specs {
            let name = spec.name.value.as_str();
            for objective in SPEC_OBJECTIVES {
                let mut chosen = None;
                for n in 1..=SPEC_MAX_HORIZON {
                    let m = emitted(file, name, n, objective);
                    if m.n_binaries() > SPEC_MAX_BINARIES {
                        break;
                    }
                    chosen = Some((n, m));
                }
                let what = format!("{name} ({})", objective.unwrap_or("default objective"));
                let (n, m) = chosen.unwrap_or_else(|| panic!("{what}: too many binaries at N = 1"));
                assert!(m.is_linear(), "{what}: the model is linear");
                let (truth, lps) = enumerate_pruned(&m);
                eprintln!(
                    "{what} N = {n}: {} binaries, {} rows, {truth:?} ({lps} oracle LPs)",
                    m.n_binaries(),
                    m.rows.len()
                );
                if let Some(why) = compare(&m, truth, 1e-6) {
                    failures.push(format!("{what} N = {n}: {why}"));
                }
                checked += 1;
            }
        }
    }
    // specs/monitor.mtl is a monitoring-only file (no relay to plan for).
    assert_eq!(without_relay, ["monitor.mtl"]);
    assert!(checked >= 2 * 15, "{checked} spec models checked");
    assert!(
        failures.is_empty(),
        "{} disagreements:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
