//! A bounded dual simplex for the linear relaxations of the search.
//!
//! Consumes: a linear [`Model`] (rows, bounds, linear objective; binaries relaxed to `[0, 1]`).
//! Produces: a [`Simplex`] that keeps its basis between solves, so a node whose bounds differ
//! from the previous solve's in a few binaries is re-optimised in a handful of dual pivots.
//!
//! Form: every row `i` gets a logical variable `sᵢ = aᵢᵀx` bounded by the row's sides, so the
//! constraints read `A x − s = 0` with bounds on all `n + m` variables. The data are scaled by
//! powers of two (geometric row/column scaling) and the costs by one power of two; results are
//! unscaled before they leave. A solve is: place the nonbasic variables at their (new) bounds,
//! make the reduced costs dual feasible (bound flips for boxed variables, cost shifts for the
//! others), run the dual simplex (dual steepest-edge pricing, bound-flipping ratio test with a
//! Harris tolerance), then remove the shifts and let the primal simplex clean up what they hid
//! (this is also where unboundedness is found). The basis is factorised by [`lu::Factor`] and
//! refactorised every [`REFACTOR_EVERY`] updates; a solve that fails numerically is retried
//! once from the slack basis, and that recovery is counted in [`LpStats`].
//!
//! With a deadline ([`Relaxation::set_deadline`]) both phases read the clock every
//! [`CLOCK_EVERY`] passes of their loop, the first before any pivot, and a solve past it stops
//! with [`RelaxStatus::TimeLimit`] (nothing proven) and leaves the basis usable for the next
//! solve. Without one no clock is read and the iterations are exactly those of a solve
//! without deadline support.

pub mod lu;
#[cfg(test)]
mod tests;

use std::time::Instant;

use crate::milp::{Model, Sense};
use crate::solve::presolve::min_contribution;
use crate::solve::relaxation::{Proof, RelaxOutcome, RelaxStatus, Relaxation, WarmStart};
use lu::Factor;

/// Basis updates between refactorisations (Forrest–Tomlin updates stay sparse: 100 measured
/// 10 % faster per iteration than 32 on `benches/lp.rs`).
pub const REFACTOR_EVERY: usize = 100;
/// Primal feasibility tolerance (scaled).
const TOL_P: f64 = 1e-7;
/// Dual feasibility tolerance (scaled).
const TOL_D: f64 = 1e-7;
/// Smallest pivot accepted by a ratio test.
const TOL_PIV: f64 = 1e-7;
/// Iteration limit of one solve, per row and column of the problem.
const ITERATIONS_PER_DIM: usize = 20;
/// Consecutive dual degenerate pivots after which the costs are perturbed.
const DEGENERATE_STEPS: u32 = 30;
/// Passes of a phase's loop (one pivot, with its bound flips) between two reads of the clock
/// when a deadline is set. A pass prices all rows and forms a pivot row over all n + m
/// columns: measured 78 µs on the paper's s1_phi1 root LP and 629 µs on a 1000-state relay,
/// against about 50 ns for `Instant::now`. Every 64 passes the clock costs under 0.001 % of a
/// pass on these models, and stays negligible on models a hundred times smaller, whose passes
/// are the cheapest; a solve overshoots its deadline by at most 64 passes (about 40 ms on the
/// 1000-state relay). `docs/solver.md`, "Time limits".
pub const CLOCK_EVERY: u64 = 64;

/// Where a variable stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarState {
    /// In the basis at this position.
    Basic(u32),
    /// Nonbasic at its lower bound.
    Lower,
    /// Nonbasic at its upper bound.
    Upper,
    /// Nonbasic free variable held at zero.
    Zero,
}

/// A basis to restart from: the state of every variable (structural, then logical) and the
/// dual steepest-edge weights of its positions. Restarting with the weights the basis was left
/// with, not unit weights, cut the pivots per node solve by a third on the paper's N = 20 models.
#[derive(Clone, Debug, PartialEq)]
pub struct Basis(Vec<VarState>, Vec<f64>);

/// Work counters of one [`Simplex`], summed over its solves.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LpStats {
    /// Simplex pivots and bound flips of the ratio test that moved the basis.
    pub iterations: u64,
    /// Factorisations.
    pub refactors: u64,
    /// Solves that failed from the warm basis and were re-solved from the slack basis.
    pub recoveries: u64,
    /// The part of `iterations` spent in the primal clean-up phase.
    pub primal_iterations: u64,
}

/// How a single phase ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    Optimal,
    Infeasible,
    Unbounded,
    Limit,
    /// The limit stopped the dual phase on unshifted costs: the objective is a bound.
    DualLimit,
    /// The dual objective passed the caller's cutoff on unshifted costs.
    Cutoff,
    /// The deadline passed; nothing is proven.
    Deadline,
    Trouble,
}

/// What [`Simplex`] saves for [`Relaxation::remember`].
#[derive(Clone)]
struct Saved {
    head: Vec<usize>,
    state: Vec<VarState>,
    x: Vec<f64>,
    d: Vec<f64>,
    weights: Vec<f64>,
    factor: Option<Factor>,
}

/// The dual simplex over one model's rows; bounds change between solves.
pub struct Simplex {
    saved: Option<Saved>,
    /// Solves stop once this instant has passed ([`Relaxation::set_deadline`]).
    deadline: Option<Instant>,
    n: usize,
    m: usize,
    /// The scaled columns of `A` as `(row, value)` pairs (`col_start` per structural), and
    /// each logical's column `(i, −1)`: a refactorisation borrows them as slices.
    col_start: Vec<usize>,
    col_entries: Vec<(usize, f64)>,
    logical_entries: Vec<(usize, f64)>,
    row_start: Vec<usize>,
    row_col: Vec<usize>,
    row_val: Vec<f64>,
    col_scale: Vec<f64>,
    cost_scale: f64,
    cost: Vec<f64>,
    shift: Vec<f64>,
    objective_constant: f64,
    /// Objective coefficients of the structurals, unscaled.
    raw_cost: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    head: Vec<usize>,
    state: Vec<VarState>,
    x: Vec<f64>,
    d: Vec<f64>,
    weights: Vec<f64>,
    factor: Option<Factor>,
    stats: LpStats,
    work: Vec<f64>,
    row_buf: Vec<f64>,
    rho: Vec<f64>,
    col: Vec<f64>,
    tau: Vec<f64>,
    spike: Vec<(usize, f64)>,
    /// Buffers of the dual ratio test: its candidates `(ratio, variable)`, the bound flips it
    /// chose, and their change of the basic values.
    cands: Vec<(f64, usize)>,
    flips: Vec<usize>,
    dx: Vec<f64>,
    /// The current solve stops once its dual objective (a lower bound) exceeds this.
    cutoff: f64,
    /// The model's own bounds of the structurals (scaled), valid at every node.
    model_lo: Vec<f64>,
    model_hi: Vec<f64>,
    /// How the last solve ended, for [`Relaxation::proof`].
    ended: Ended,
}

/// How the last solve ended, as far as a dual proof is concerned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ended {
    /// No proof to give.
    Other,
    /// Dual infeasible row: `rho` holds row `p` of `B⁻¹`.
    Infeasible,
    /// Optimal or stopped at the cutoff on a dual feasible basis.
    Bounded,
}

/// Relative size (to the largest) below which a multiplier or a coefficient of a dual proof is
/// rounding noise and dropped.
const PROOF_DROP: f64 = 1e-9;

/// One pass of geometric scaling: every line (a row or a column, as `key` maps a triplet to
/// `(line, cross, value)`) is scaled by the power of two nearest `1/√(min·max)` of its scaled
/// entries, with the cross direction's current factors `cross`.
fn scale_pass(
    triplets: &[(usize, usize, f64)],
    line: &mut [f64],
    cross: &[f64],
    key: impl Fn(&(usize, usize, f64)) -> (usize, usize, f64),
) {
    let mut lmin = vec![f64::INFINITY; line.len()];
    let mut lmax = vec![0.0f64; line.len()];
    for t in triplets {
        let (l, c, v) = key(t);
        let a = (v * line[l] * cross[c]).abs();
        lmin[l] = lmin[l].min(a);
        lmax[l] = lmax[l].max(a);
    }
    for (k, f) in line.iter_mut().enumerate() {
        if lmax[k] > 0.0 {
            *f *= pow2(1.0 / (lmin[k] * lmax[k]).sqrt());
        }
    }
}

/// A steepest-edge weight kept in a range where the pricing ratio stays meaningful.
fn sane_weight(w: f64) -> f64 {
    if w.is_finite() {
        w.clamp(1e-6, 1e12)
    } else {
        1.0
    }
}

fn pow2(v: f64) -> f64 {
    if v.is_finite() && v > 0.0 {
        2f64.powi(v.log2().round() as i32)
    } else {
        1.0
    }
}

impl Simplex {
    /// Builds the simplex for a linear model; cones or quadratic terms are an error.
    pub fn new(model: &Model) -> Result<Self, String> {
        if !model.is_linear() {
            return Err("the simplex takes linear models only".into());
        }
        let n = model.vars.len();
        let m = model.rows.len();
        let mut triplets: Vec<(usize, usize, f64)> = Vec::new();
        let mut row_lo = Vec::with_capacity(m);
        let mut row_hi = Vec::with_capacity(m);
        for (i, row) in model.rows.iter().enumerate() {
            for &(v, c) in row.expr.terms() {
                if c != 0.0 {
                    triplets.push((i, v.index(), c));
                }
            }
            let rhs = row.rhs - row.expr.constant_part();
            match row.sense {
                Sense::Le => {
                    row_lo.push(f64::NEG_INFINITY);
                    row_hi.push(rhs);
                }
                Sense::Eq => {
                    row_lo.push(rhs);
                    row_hi.push(rhs);
                }
            }
        }
        // Geometric scaling by powers of two, a few passes.
        let mut rs = vec![1.0; m];
        let mut cs = vec![1.0; n];
        for _ in 0..4 {
            scale_pass(&triplets, &mut rs, &cs, |&(i, j, v)| (i, j, v));
            scale_pass(&triplets, &mut cs, &rs, |&(i, j, v)| (j, i, v));
        }
        let mut col_count = vec![0usize; n + 1];
        let mut row_count = vec![0usize; m + 1];
        for &(i, j, _) in &triplets {
            col_count[j + 1] += 1;
            row_count[i + 1] += 1;
        }
        for j in 0..n {
            col_count[j + 1] += col_count[j];
        }
        for i in 0..m {
            row_count[i + 1] += row_count[i];
        }
        let nnz = triplets.len();
        let mut col_entries = vec![(0, 0.0); nnz];
        let mut row_col = vec![0; nnz];
        let mut row_val = vec![0.0; nnz];
        let mut cfill = col_count.clone();
        let mut rfill = row_count.clone();
        for &(i, j, v) in &triplets {
            let a = v * rs[i] * cs[j];
            col_entries[cfill[j]] = (i, a);
            cfill[j] += 1;
            row_col[rfill[i]] = j;
            row_val[rfill[i]] = a;
            rfill[i] += 1;
        }
        let mut raw_cost = vec![0.0; n];
        for &(v, c) in model.objective.linear.terms() {
            raw_cost[v.index()] += c;
        }
        let cmax = raw_cost
            .iter()
            .zip(&cs)
            .fold(0.0f64, |a, (&c, &s)| a.max((c * s).abs()));
        let cost_scale = if cmax > 0.0 { pow2(1.0 / cmax) } else { 1.0 };
        let mut cost = vec![0.0; n + m];
        for j in 0..n {
            cost[j] = raw_cost[j] * cs[j] * cost_scale;
        }
        let mut lo = vec![0.0; n + m];
        let mut hi = vec![0.0; n + m];
        for (j, v) in model.vars.iter().enumerate() {
            lo[j] = v.lo / cs[j];
            hi[j] = v.hi / cs[j];
        }
        for i in 0..m {
            lo[n + i] = row_lo[i] * rs[i];
            hi[n + i] = row_hi[i] * rs[i];
        }
        let mut s = Self {
            saved: None,
            deadline: None,
            n,
            m,
            col_start: col_count,
            col_entries,
            logical_entries: (0..m).map(|i| (i, -1.0)).collect(),
            row_start: row_count,
            row_col,
            row_val,
            col_scale: cs,
            cost_scale,
            cost,
            shift: vec![0.0; n + m],
            objective_constant: model.objective.linear.constant_part(),
            raw_cost,
            lo,
            hi,
            head: Vec::new(),
            state: Vec::new(),
            x: vec![0.0; n + m],
            d: vec![0.0; n + m],
            weights: vec![1.0; m],
            factor: None,
            stats: LpStats::default(),
            work: Vec::new(),
            row_buf: vec![0.0; n + m],
            rho: Vec::new(),
            col: Vec::new(),
            tau: Vec::new(),
            spike: Vec::new(),
            cands: Vec::new(),
            flips: Vec::new(),
            dx: Vec::new(),
            cutoff: f64::INFINITY,
            model_lo: Vec::new(),
            model_hi: Vec::new(),
            ended: Ended::Other,
        };
        s.model_lo = s.lo[..n].to_vec();
        s.model_hi = s.hi[..n].to_vec();
        s.slack_basis();
        Ok(s)
    }

    /// Work counters so far.
    pub fn stats(&self) -> LpStats {
        self.stats
    }

    /// The current basis.
    pub fn basis(&self) -> Basis {
        Basis(self.state.clone(), self.weights.clone())
    }

    /// Restarts the next solve from `basis` (as returned by [`Simplex::basis`]).
    pub fn set_basis(&mut self, basis: &Basis) {
        if basis.0 == self.state {
            return;
        }
        self.state.clone_from(&basis.0);
        for (j, s) in self.state.iter().enumerate() {
            if let VarState::Basic(p) = *s {
                self.head[p as usize] = j;
            }
        }
        self.factor = None;
        self.weights.clone_from(&basis.1);
    }

    fn slack_basis(&mut self) {
        let (n, m) = (self.n, self.m);
        self.head = (n..n + m).collect();
        self.state = vec![VarState::Lower; n + m];
        for i in 0..m {
            self.state[n + i] = VarState::Basic(i as u32);
        }
        self.factor = None;
        self.weights = vec![1.0; m];
    }

    /// Scaled column of variable `j` as `(row, value)` pairs.
    fn column(&self, j: usize) -> &[(usize, f64)] {
        if j < self.n {
            &self.col_entries[self.col_start[j]..self.col_start[j + 1]]
        } else {
            std::slice::from_ref(&self.logical_entries[j - self.n])
        }
    }

    /// Adds `scale · a_j` to the row-indexed `out`.
    fn add_column(&self, j: usize, scale: f64, out: &mut [f64]) {
        if j < self.n {
            for &(i, a) in self.column(j) {
                out[i] += scale * a;
            }
        } else {
            out[j - self.n] -= scale;
        }
    }

    fn dot_column(&self, j: usize, y: &[f64]) -> f64 {
        if j < self.n {
            self.column(j).iter().map(|&(i, a)| a * y[i]).sum()
        } else {
            -y[j - self.n]
        }
    }

    fn nonbasic_state(&self, j: usize) -> VarState {
        let (lo, hi) = (self.lo[j], self.hi[j]);
        if lo.is_finite() && (self.d[j] >= 0.0 || !hi.is_finite()) {
            VarState::Lower
        } else if hi.is_finite() {
            VarState::Upper
        } else {
            VarState::Zero
        }
    }

    /// Factorises the basis, swapping slacks in for dependent columns.
    fn refactor(&mut self) -> bool {
        for _ in 0..4 {
            let cols: Vec<&[(usize, f64)]> = self.head.iter().map(|&j| self.column(j)).collect();
            let factored = Factor::new(self.m, &cols);
            self.stats.refactors += 1;
            match factored {
                Ok(f) => {
                    self.factor = Some(f);
                    return true;
                }
                Err(sing) => {
                    for (&p, &r) in sing.positions.iter().zip(&sing.rows) {
                        let out = self.head[p];
                        let slack = self.n + r;
                        if matches!(self.state[slack], VarState::Basic(_)) {
                            continue;
                        }
                        self.head[p] = slack;
                        self.state[slack] = VarState::Basic(p as u32);
                        self.state[out] = self.nonbasic_state(out);
                        self.weights[p] = 1.0;
                    }
                }
            }
        }
        false
    }

    /// Places every nonbasic variable on its bound (as its state says) and recomputes the
    /// basic values.
    fn compute_primal(&mut self) {
        let mut rhs = vec![0.0; self.m];
        for j in 0..self.n + self.m {
            let v = match self.state[j] {
                VarState::Basic(_) => continue,
                VarState::Lower => self.lo[j],
                VarState::Upper => self.hi[j],
                VarState::Zero => 0.0,
            };
            self.x[j] = v;
            if v != 0.0 {
                self.add_column(j, -v, &mut rhs);
            }
        }
        let f = self.factor.as_ref().expect("factorised");
        f.ftran(&mut rhs, &mut self.work);
        for (p, &j) in self.head.iter().enumerate() {
            self.x[j] = rhs[p];
        }
    }

    /// Recomputes the duals and reduced costs from the (shifted) costs.
    fn compute_dual(&mut self) {
        let mut y: Vec<f64> = self
            .head
            .iter()
            .map(|&j| self.cost[j] + self.shift[j])
            .collect();
        let f = self.factor.as_ref().expect("factorised");
        f.btran(&mut y, &mut self.work);
        for j in 0..self.n + self.m {
            self.d[j] = match self.state[j] {
                VarState::Basic(_) => 0.0,
                _ => self.cost[j] + self.shift[j] - self.dot_column(j, &y),
            };
        }
    }

    /// Makes the nonbasic reduced costs dual feasible: boxed variables move to the bound their
    /// reduced cost asks for, the others get a cost shift. Returns whether any state changed.
    fn make_dual_feasible(&mut self) -> bool {
        let mut moved = false;
        for j in 0..self.n + self.m {
            let d = self.d[j];
            let (lo, hi) = (self.lo[j], self.hi[j]);
            let want = match self.state[j] {
                VarState::Basic(_) => continue,
                VarState::Lower if d >= -TOL_D => continue,
                VarState::Upper if d <= TOL_D => continue,
                VarState::Zero if d.abs() <= TOL_D => continue,
                _ if lo == hi => continue,
                VarState::Lower | VarState::Zero if d < 0.0 && hi.is_finite() => VarState::Upper,
                VarState::Upper | VarState::Zero if d > 0.0 && lo.is_finite() => VarState::Lower,
                _ => {
                    self.shift[j] -= d;
                    self.d[j] = 0.0;
                    continue;
                }
            };
            self.state[j] = want;
            moved = true;
        }
        moved
    }

    /// Moves every nonbasic reduced cost away from zero by a small deterministic pseudo-random
    /// amount (recorded as a cost shift), which breaks the ties that let a dual degenerate
    /// problem stall; the primal clean-up removes the shifts afterwards.
    fn perturb(&mut self) {
        let mut r = 0x9e37_79b9_7f4a_7c15u64;
        for j in 0..self.n + self.m {
            r ^= r << 13;
            r ^= r >> 7;
            r ^= r << 17;
            if self.lo[j] == self.hi[j] {
                continue;
            }
            let u = (r >> 11) as f64 / (1u64 << 53) as f64;
            let delta = (1.0 + u) * 1e-6 * (1.0 + self.cost[j].abs());
            let signed = match self.state[j] {
                VarState::Lower => delta,
                VarState::Upper => -delta,
                VarState::Basic(_) | VarState::Zero => continue,
            };
            self.d[j] += signed;
            self.shift[j] += signed;
        }
    }

    /// The bound a basic value violates by more than the tolerance, as `(violation², target)`.
    fn infeasibility(&self, j: usize) -> Option<(f64, f64)> {
        let v = self.x[j];
        if v < self.lo[j] - TOL_P {
            Some(((self.lo[j] - v).powi(2), self.lo[j]))
        } else if v > self.hi[j] + TOL_P {
            Some(((v - self.hi[j]).powi(2), self.hi[j]))
        } else {
            None
        }
    }

    /// Row `p` of `B⁻¹ N` into `row_buf` (indexed by variable) from `rho = B⁻ᵀ e_p`.
    fn pivot_row(&mut self, rho: &[f64]) {
        let n = self.n;
        for (i, &r) in rho.iter().enumerate() {
            self.row_buf[n + i] = -r;
        }
        self.row_buf[..n].iter_mut().for_each(|v| *v = 0.0);
        for (i, &r) in rho.iter().enumerate() {
            if r != 0.0 {
                for k in self.row_start[i]..self.row_start[i + 1] {
                    self.row_buf[self.row_col[k]] += r * self.row_val[k];
                }
            }
        }
    }

    /// Absorbs the basis change at position `p` (entering column's spike in `self.spike`,
    /// pivot `alpha_p`) into the factor. An unstable update is replaced by a fresh
    /// factorisation with recomputed values: `Some(true)`; `None` when even that fails.
    fn absorb(&mut self, p: usize, alpha_p: f64) -> Option<bool> {
        let f = self.factor.as_mut().expect("factorised");
        if f.update(p, alpha_p, &self.spike).is_ok() {
            return Some(false);
        }
        self.refresh().then_some(true)
    }

    fn refresh(&mut self) -> bool {
        if !self.refactor() {
            return false;
        }
        self.compute_primal();
        self.compute_dual();
        true
    }

    /// Whether the deadline has passed, read only at every [`CLOCK_EVERY`]-th `pass` of a
    /// phase's loop (pass 0 included) and never without a deadline.
    fn out_of_time(&self, pass: u64) -> bool {
        self.deadline
            .is_some_and(|d| pass % CLOCK_EVERY == 0 && Instant::now() >= d)
    }

    /// The dual simplex from a dual feasible basis.
    fn dual(&mut self, limit: u64) -> Phase {
        let mut retried = false;
        let mut degenerate = 0u32;
        let mut perturbed = false;
        let mut pass = 0u64;
        loop {
            if degenerate >= DEGENERATE_STEPS && !perturbed {
                self.perturb();
                perturbed = true;
            }
            if self.stats.iterations >= limit {
                return Phase::Limit;
            }
            if self.out_of_time(pass) {
                return Phase::Deadline;
            }
            pass += 1;
            let f = self.factor.as_ref().expect("factorised");
            if f.updates() >= REFACTOR_EVERY || f.bloated() {
                if !self.refresh() {
                    return Phase::Trouble;
                }
                if self.make_dual_feasible() {
                    self.compute_primal();
                }
            }
            // Pricing: dual steepest edge.
            let mut best = None;
            let mut best_score = 0.0;
            for (p, &j) in self.head.iter().enumerate() {
                if let Some((viol, target)) = self.infeasibility(j) {
                    let score = viol / self.weights[p];
                    if score > best_score {
                        best_score = score;
                        best = Some((p, target));
                    }
                }
            }
            let Some((p, target)) = best else {
                return Phase::Optimal;
            };
            let leaving = self.head[p];
            let delta = self.x[leaving] - target;
            let mut rho = std::mem::take(&mut self.rho);
            rho.clear();
            rho.resize(self.m, 0.0);
            rho[p] = 1.0;
            let f = self.factor.as_ref().expect("factorised");
            f.btran(&mut rho, &mut self.work);
            self.pivot_row(&rho);
            // Candidates of the ratio test, with α̃ = ∓α so that the leaving value moves to
            // its target as the entering variable moves away from its bound.
            let sign = if delta < 0.0 { -1.0 } else { 1.0 };
            let mut cands = std::mem::take(&mut self.cands);
            cands.clear();
            for j in 0..self.n + self.m {
                let a = sign * self.row_buf[j];
                let ok = match self.state[j] {
                    VarState::Basic(_) => false,
                    _ if self.lo[j] == self.hi[j] => false,
                    VarState::Lower => a > TOL_PIV,
                    VarState::Upper => a < -TOL_PIV,
                    VarState::Zero => a.abs() > TOL_PIV,
                };
                if ok {
                    let t = (self.d[j] / a).max(0.0);
                    cands.push((t, j));
                }
            }
            if cands.is_empty() {
                if retried {
                    // Row p of B⁻¹ is the Farkas proof: kept for `Relaxation::proof`.
                    self.rho = rho;
                    return Phase::Infeasible;
                }
                retried = true;
                if !self.refresh() {
                    return Phase::Trouble;
                }
                continue;
            }
            retried = false;
            cands.sort_by(|a, b| a.0.total_cmp(&b.0));
            // Bound flipping: pass breakpoints of boxed variables while the slope stays positive.
            let mut slope = delta.abs();
            let mut first = 0;
            while first < cands.len() {
                let j = cands[first].1;
                let range = self.hi[j] - self.lo[j];
                let drop = self.row_buf[j].abs() * range;
                if range.is_finite() && slope - drop > 0.0 && first + 1 < cands.len() {
                    slope -= drop;
                    first += 1;
                } else {
                    break;
                }
            }
            // Harris: among the remaining candidates within the relaxed ratio, the largest pivot.
            let bound = cands[first..]
                .iter()
                .map(|&(_, j)| (self.d[j].abs() + TOL_D) / self.row_buf[j].abs())
                .fold(f64::INFINITY, f64::min);
            let mut q = cands[first].1;
            let mut qa = 0.0;
            for &(t, j) in &cands[first..] {
                if t > bound {
                    break;
                }
                if self.row_buf[j].abs() > qa {
                    qa = self.row_buf[j].abs();
                    q = j;
                }
            }
            let mut flips = std::mem::take(&mut self.flips);
            flips.clear();
            flips.extend(cands[..first].iter().map(|&(_, j)| j));
            let alpha_r = self.row_buf[q];
            // Entering column.
            let mut col = std::mem::take(&mut self.col);
            col.clear();
            col.resize(self.m, 0.0);
            self.add_column(q, 1.0, &mut col);
            let f = self.factor.as_ref().expect("factorised");
            f.ftran_spike(&mut col, &mut self.work, &mut self.spike);
            let alpha_c = col[p];
            if (alpha_c - alpha_r).abs() > 1e-6 * (1.0 + alpha_r.abs()) || alpha_c.abs() < 1e-11 {
                self.stats.recoveries += 1;
                if f.updates() == 0 || !self.refresh() {
                    return Phase::Trouble;
                }
                continue;
            }
            // Dual update.
            let theta_d = self.d[q] / alpha_r;
            let moved = theta_d.abs() >= 1e-12;
            if moved {
                degenerate = 0;
            } else {
                degenerate += 1;
            }
            for j in 0..self.n + self.m {
                if !matches!(self.state[j], VarState::Basic(_)) {
                    self.d[j] -= theta_d * self.row_buf[j];
                }
            }
            self.d[q] = 0.0;
            self.d[leaving] = -theta_d;
            // Bound flips move the basic values.
            if !flips.is_empty() {
                let mut dx = std::mem::take(&mut self.dx);
                dx.clear();
                dx.resize(self.m, 0.0);
                for &j in &flips {
                    let (from, to, st) = match self.state[j] {
                        VarState::Lower => (self.lo[j], self.hi[j], VarState::Upper),
                        _ => (self.hi[j], self.lo[j], VarState::Lower),
                    };
                    self.state[j] = st;
                    self.x[j] = to;
                    self.add_column(j, to - from, &mut dx);
                }
                f.ftran(&mut dx, &mut self.work);
                for (pp, &jj) in self.head.iter().enumerate() {
                    self.x[jj] -= dx[pp];
                }
                self.dx = dx;
            }
            // Primal step.
            let theta_p = (self.x[leaving] - target) / alpha_c;
            for (pp, &jj) in self.head.iter().enumerate() {
                self.x[jj] -= theta_p * col[pp];
            }
            self.x[q] += theta_p;
            self.x[leaving] = target;
            // Steepest-edge weights: τ = B⁻¹ ρ.
            let mut tau = std::mem::take(&mut self.tau);
            tau.clone_from(&rho);
            f.ftran(&mut tau, &mut self.work);
            let wp = self.weights[p];
            for i in 0..self.m {
                if i != p && col[i] != 0.0 {
                    let r = col[i] / alpha_c;
                    self.weights[i] = sane_weight(self.weights[i] - 2.0 * r * tau[i] + r * r * wp);
                }
            }
            self.weights[p] = sane_weight(wp / (alpha_c * alpha_c));
            // Basis change.
            self.state[leaving] = if delta < 0.0 {
                VarState::Lower
            } else {
                VarState::Upper
            };
            if self.lo[leaving] == self.hi[leaving] {
                self.state[leaving] = VarState::Lower;
            }
            self.state[q] = VarState::Basic(p as u32);
            self.head[p] = q;
            let absorbed = self.absorb(p, alpha_c);
            self.stats.iterations += 1 + flips.len() as u64;
            self.rho = rho;
            self.col = col;
            self.tau = tau;
            self.cands = cands;
            self.flips = flips;
            match absorbed {
                None => return Phase::Trouble,
                Some(true) => {
                    if self.make_dual_feasible() {
                        self.compute_primal();
                    }
                }
                Some(false) => {}
            }
            if moved && self.past_cutoff() {
                return Phase::Cutoff;
            }
        }
    }

    /// Whether the current objective, on unshifted costs, exceeds the cutoff: the basis is
    /// dual feasible, so the objective is a lower bound on this solve's optimum and the node
    /// can be pruned without finishing it.
    fn past_cutoff(&self) -> bool {
        self.cutoff < f64::INFINITY
            && self.current_objective() > self.cutoff
            && self.shift.iter().all(|&s| s == 0.0)
    }

    /// The primal simplex from a primal feasible basis (Dantzig pricing, Harris ratio test).
    fn primal(&mut self, limit: u64) -> Phase {
        let mut pass = 0u64;
        loop {
            if self.stats.iterations >= limit {
                return Phase::Limit;
            }
            if self.out_of_time(pass) {
                return Phase::Deadline;
            }
            pass += 1;
            let f = self.factor.as_ref().expect("factorised");
            if (f.updates() >= REFACTOR_EVERY || f.bloated()) && !self.refresh() {
                return Phase::Trouble;
            }
            self.compute_dual();
            let mut best = None;
            let mut best_v = TOL_D;
            for j in 0..self.n + self.m {
                let d = self.d[j];
                if self.lo[j] == self.hi[j] {
                    continue;
                }
                let dir = match self.state[j] {
                    VarState::Basic(_) => continue,
                    VarState::Lower if d < -best_v => 1.0,
                    VarState::Upper if d > best_v => -1.0,
                    VarState::Zero if d.abs() > best_v => -d.signum(),
                    _ => continue,
                };
                best_v = d.abs();
                best = Some((j, dir));
            }
            let Some((q, dir)) = best else {
                return Phase::Optimal;
            };
            let mut col = vec![0.0; self.m];
            self.add_column(q, 1.0, &mut col);
            let f = self.factor.as_ref().expect("factorised");
            f.ftran_spike(&mut col, &mut self.work, &mut self.spike);
            // x_B(θ) = x_B − dir·θ·col.
            let limit_of = |s: &Self, p: usize, relax: f64| -> f64 {
                let j = s.head[p];
                let rate = -dir * col[p];
                if rate < -TOL_PIV && s.lo[j].is_finite() {
                    (s.x[j] - s.lo[j] + relax) / -rate
                } else if rate > TOL_PIV && s.hi[j].is_finite() {
                    (s.hi[j] - s.x[j] + relax) / rate
                } else {
                    f64::INFINITY
                }
            };
            let harris = (0..self.m)
                .map(|p| limit_of(self, p, TOL_P))
                .fold(f64::INFINITY, f64::min);
            let own = self.hi[q] - self.lo[q];
            if harris == f64::INFINITY && !own.is_finite() {
                return Phase::Unbounded;
            }
            let exact = (0..self.m)
                .map(|p| limit_of(self, p, 0.0))
                .fold(f64::INFINITY, f64::min);
            let mut leave = None;
            if own > exact {
                let mut la = 0.0;
                for (p, &a) in col.iter().enumerate() {
                    let t = limit_of(self, p, 0.0);
                    if t <= harris && a.abs() > la {
                        la = a.abs();
                        leave = Some((p, t.max(0.0)));
                    }
                }
            }
            let theta = leave.map_or(own, |(_, t)| t);
            for (pp, &jj) in self.head.iter().enumerate() {
                self.x[jj] -= dir * theta * col[pp];
            }
            self.x[q] += dir * theta;
            self.stats.iterations += 1;
            self.stats.primal_iterations += 1;
            match leave {
                Some((p, _)) => {
                    let leaving = self.head[p];
                    let rate = -dir * col[p];
                    self.state[leaving] = if rate < 0.0 {
                        self.x[leaving] = self.lo[leaving];
                        VarState::Lower
                    } else {
                        self.x[leaving] = self.hi[leaving];
                        VarState::Upper
                    };
                    self.state[q] = VarState::Basic(p as u32);
                    self.head[p] = q;
                    if self.absorb(p, col[p]).is_none() {
                        return Phase::Trouble;
                    }
                }
                None => {
                    self.state[q] = if dir > 0.0 {
                        VarState::Upper
                    } else {
                        VarState::Lower
                    };
                }
            }
        }
    }

    /// One solve from the current basis: the phase result.
    fn run(&mut self, limit: u64) -> Phase {
        if self.factor.is_none() {
            if !self.refactor() {
                return Phase::Trouble;
            }
            self.compute_dual();
        }
        // States may point at bounds that are now infinite.
        for j in 0..self.n + self.m {
            let st = self.state[j];
            let bad = match st {
                VarState::Basic(_) => false,
                VarState::Lower => !self.lo[j].is_finite(),
                VarState::Upper => !self.hi[j].is_finite(),
                VarState::Zero => self.lo[j].is_finite() || self.hi[j].is_finite(),
            };
            if bad {
                self.state[j] = self.nonbasic_state(j);
            }
        }
        self.make_dual_feasible();
        self.compute_primal();
        match self.dual(limit) {
            Phase::Optimal => {}
            other => {
                let shifted = self.shift.iter().any(|&s| s != 0.0);
                self.shift.iter_mut().for_each(|s| *s = 0.0);
                return if other == Phase::Limit && !shifted {
                    Phase::DualLimit
                } else {
                    other
                };
            }
        }
        if self.shift.iter().any(|&s| s != 0.0) {
            self.shift.iter_mut().for_each(|s| *s = 0.0);
            return self.primal(limit);
        }
        // Harris steps may leave small dual infeasibilities; the primal simplex removes them.
        let dual_infeasible = (0..self.n + self.m).any(|j| match self.state[j] {
            _ if self.lo[j] == self.hi[j] => false,
            VarState::Basic(_) => false,
            VarState::Lower => self.d[j] < -TOL_D,
            VarState::Upper => self.d[j] > TOL_D,
            VarState::Zero => self.d[j].abs() > TOL_D,
        });
        if dual_infeasible {
            self.primal(limit)
        } else {
            Phase::Optimal
        }
    }

    /// Solves with structural bounds `lo ≤ x ≤ hi` and at most `max_iterations` pivots.
    pub fn solve_limited(&mut self, lo: &[f64], hi: &[f64], max_iterations: u64) -> RelaxOutcome {
        self.solve_with_cutoff(lo, hi, max_iterations, f64::INFINITY)
    }

    /// [`Simplex::solve_limited`] that stops as soon as the dual objective proves the optimum
    /// above `cutoff` ([`RelaxStatus::Cutoff`], with that bound as the objective).
    pub fn solve_with_cutoff(
        &mut self,
        lo: &[f64],
        hi: &[f64],
        max_iterations: u64,
        cutoff: f64,
    ) -> RelaxOutcome {
        self.cutoff = cutoff;
        for j in 0..self.n {
            self.lo[j] = lo[j] / self.col_scale[j];
            self.hi[j] = hi[j] / self.col_scale[j];
        }
        let start = self.stats.iterations;
        let cap = (ITERATIONS_PER_DIM * (self.n + self.m)) as u64 + 100;
        let budget = max_iterations.min(cap);
        let mut phase = self.run(start + budget);
        if phase == Phase::Trouble {
            self.stats.recoveries += 1;
            self.slack_basis();
            phase = self.run(start + budget);
        }
        let iterations = self.stats.iterations - start;
        let limited = max_iterations < cap;
        self.ended = match phase {
            Phase::Infeasible => Ended::Infeasible,
            Phase::Cutoff | Phase::Optimal => Ended::Bounded,
            _ => Ended::Other,
        };
        let status = match phase {
            Phase::Optimal => RelaxStatus::Optimal,
            Phase::Infeasible => RelaxStatus::Infeasible,
            Phase::Unbounded => RelaxStatus::Unbounded,
            Phase::Cutoff => {
                return RelaxOutcome {
                    status: RelaxStatus::Cutoff,
                    objective: self.current_objective(),
                    iterations,
                    ..RelaxOutcome::without_point(RelaxStatus::Cutoff, self.n)
                };
            }
            Phase::DualLimit | Phase::Limit if limited => {
                // Only a dual simplex stopped on the original costs proves a bound: one stopped
                // with shifted or perturbed costs (`Limit`) bounds the shifted problem only.
                let objective = if phase == Phase::DualLimit {
                    self.current_objective()
                } else {
                    f64::NEG_INFINITY
                };
                return RelaxOutcome {
                    status: RelaxStatus::IterationLimit,
                    objective,
                    iterations,
                    ..RelaxOutcome::without_point(RelaxStatus::IterationLimit, self.n)
                };
            }
            Phase::Limit | Phase::DualLimit => {
                RelaxStatus::Failed("simplex iteration limit".into())
            }
            Phase::Trouble => RelaxStatus::Failed("singular basis".into()),
            Phase::Deadline => {
                // The cost shifts are gone: recompute the reduced costs from the true costs,
                // so that the next solve starts from a consistent basis.
                if self.factor.is_some() {
                    self.compute_dual();
                }
                return RelaxOutcome::out_of_time(self.n, iterations);
            }
        };
        if status != RelaxStatus::Optimal {
            return RelaxOutcome {
                iterations,
                ..RelaxOutcome::without_point(status, self.n)
            };
        }
        let x: Vec<f64> = (0..self.n)
            .map(|j| (self.x[j] * self.col_scale[j]).clamp(lo[j], hi[j]))
            .collect();
        let objective = self.objective_of(&x);
        RelaxOutcome {
            status,
            x,
            objective,
            inaccurate: false,
            iterations,
        }
    }

    fn objective_of(&self, x: &[f64]) -> f64 {
        self.objective_constant
            + x.iter()
                .zip(&self.raw_cost)
                .map(|(a, c)| a * c)
                .sum::<f64>()
    }

    /// The objective of the current basic solution, unclamped: while the costs are dual
    /// feasible it is the dual objective, a lower bound on the optimum.
    fn current_objective(&self) -> f64 {
        self.objective_constant
            + (0..self.n)
                .map(|j| self.x[j] * self.col_scale[j] * self.raw_cost[j])
                .sum::<f64>()
    }

    /// The dual proof of the last solve (see [`Relaxation::proof`]). With row multipliers `y`
    /// (scaled) and `λ` ∈ {0, 1}, every point with `A x = s` satisfies
    /// `λ cᵀx = Σⱼ (λ cⱼ − (Aᵀy)ⱼ) xⱼ + yᵀs`; bounding `yᵀs` over the rows' sides and, for
    /// `λ = 1`, `cᵀx` by the cutoff gives an inequality over the structurals alone. An
    /// infeasible solve takes `y` = row `p` of `B⁻¹` (`λ = 0`, either sign), a solve above its
    /// cutoff the duals `y = B⁻ᵀ c_B` (`λ = 1`). The proof is returned only when the bounds of
    /// the solve violate it.
    fn dual_proof(&self) -> Option<Proof> {
        let (n, m) = (self.n, self.m);
        let (y, with_objective) = match self.ended {
            Ended::Other => return None,
            Ended::Infeasible => (self.rho.clone(), false),
            Ended::Bounded => {
                if !self.cutoff.is_finite() {
                    return None;
                }
                let f = self.factor.as_ref()?;
                let mut y: Vec<f64> = self.head.iter().map(|&j| self.cost[j]).collect();
                f.btran(&mut y, &mut Vec::new());
                (y, true)
            }
        };
        if y.len() != m {
            return None;
        }
        // Any `y` gives a valid proof; rounding noise on the duals of basic logicals (zero in
        // exact arithmetic) would only meet their infinite sides, so it is zeroed.
        let largest = y.iter().fold(0.0f64, |a, &v| a.max(v.abs()));
        let y: Vec<f64> = y
            .into_iter()
            .map(|v| {
                if v.abs() <= PROOF_DROP * largest {
                    0.0
                } else {
                    v
                }
            })
            .collect();
        let mut g: Vec<f64> = if with_objective {
            self.cost[..n].to_vec()
        } else {
            vec![0.0; n]
        };
        for (i, &yi) in y.iter().enumerate() {
            if yi != 0.0 {
                for k in self.row_start[i]..self.row_start[i + 1] {
                    g[self.row_col[k]] -= yi * self.row_val[k];
                }
            }
        }
        let limit = if with_objective {
            self.cost_scale * (self.cutoff - self.objective_constant)
        } else {
            0.0
        };
        let signs: &[f64] = if with_objective { &[1.0] } else { &[1.0, -1.0] };
        signs
            .iter()
            .filter_map(|&sign| self.orient_proof(&g, &y, sign, limit))
            .next()
    }

    /// `sign · (gᵀx + yᵀs) ≤ limit` as a proof over the structurals, if the current bounds
    /// violate it.
    fn orient_proof(&self, g: &[f64], y: &[f64], sign: f64, limit: f64) -> Option<Proof> {
        let n = self.n;
        let mut rhs = limit;
        for (i, &yi) in y.iter().enumerate() {
            let a = sign * yi;
            if a != 0.0 {
                rhs -= min_contribution(a, self.lo[n + i], self.hi[n + i]);
            }
        }
        let largest = g.iter().fold(0.0f64, |a, &v| a.max(v.abs()));
        if !rhs.is_finite() || largest == 0.0 {
            return None;
        }
        let mut terms = Vec::new();
        let mut activity = 0.0;
        for (j, &gj) in g.iter().enumerate() {
            let a = sign * gj;
            if a == 0.0 {
                continue;
            }
            if a.abs() < PROOF_DROP * largest {
                // Rounding noise (on basic variables the coefficient is zero in exact
                // arithmetic): its worst contribution over the model's bounds moves to the
                // right side where that is finite, and it is taken as zero where it is not.
                let model = min_contribution(a, self.model_lo[j], self.model_hi[j]);
                if model.is_finite() {
                    rhs -= model;
                }
                continue;
            }
            activity += min_contribution(a, self.lo[j], self.hi[j]);
            terms.push((j, a / self.col_scale[j]));
        }
        let violated = activity > rhs + 1e-9 * (1.0 + rhs.abs());
        (violated && rhs.is_finite()).then_some(Proof { terms, rhs })
    }

    /// Reduced costs of the structurals at the last optimal solve, in model units (the
    /// objective's change per unit change of the variable).
    pub fn reduced_costs(&self) -> Vec<f64> {
        (0..self.n)
            .map(|j| match self.state[j] {
                VarState::Basic(_) => 0.0,
                _ => self.d[j] / (self.col_scale[j] * self.cost_scale),
            })
            .collect()
    }
}

impl Relaxation for Simplex {
    fn n_vars(&self) -> usize {
        self.n
    }

    fn solve(&mut self, lo: &[f64], hi: &[f64]) -> RelaxOutcome {
        Simplex::solve_limited(self, lo, hi, u64::MAX)
    }

    fn solve_limited(&mut self, lo: &[f64], hi: &[f64], max_iterations: u64) -> RelaxOutcome {
        Simplex::solve_limited(self, lo, hi, max_iterations)
    }

    fn solve_with_cutoff(
        &mut self,
        lo: &[f64],
        hi: &[f64],
        max_iterations: u64,
        cutoff: f64,
    ) -> RelaxOutcome {
        Simplex::solve_with_cutoff(self, lo, hi, max_iterations, cutoff)
    }

    fn set_deadline(&mut self, deadline: Option<Instant>) {
        self.deadline = deadline;
    }

    fn warm_starts(&self) -> bool {
        true
    }

    fn remember(&mut self) {
        self.saved = Some(Saved {
            head: self.head.clone(),
            state: self.state.clone(),
            x: self.x.clone(),
            d: self.d.clone(),
            weights: self.weights.clone(),
            factor: self.factor.clone(),
        });
    }

    fn recall(&mut self) {
        if let Some(s) = &self.saved {
            self.head.clone_from(&s.head);
            self.state.clone_from(&s.state);
            self.x.clone_from(&s.x);
            self.d.clone_from(&s.d);
            self.weights.clone_from(&s.weights);
            self.factor.clone_from(&s.factor);
        }
    }

    fn warm(&self) -> Option<WarmStart> {
        Some(std::rc::Rc::new(self.basis()))
    }

    fn set_warm(&mut self, state: &WarmStart) {
        self.set_basis(state);
    }

    fn proof(&self) -> Option<Proof> {
        self.dual_proof()
    }
}
