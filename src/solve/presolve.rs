//! Presolve: bound propagation, fixing and substitution of binaries, redundant rows, big-M
//! coefficient tightening, and (on request) lifting of rows by probing.
//!
//! Consumes: a [`Model`]. Produces: a [`Presolved`] model (fixed variables substituted out,
//! redundant rows dropped, big-M coefficients tightened, continuous bounds tightened to the
//! bounds the rows imply) with the map back to the original variables, or the reason the model
//! is infeasible. [`Propagator`] is also used at every node of the search to fix the binaries
//! that the branching decisions imply.

use crate::milp::{LinExpr, Model, Row, Sense, VarId, VarKind};

/// Feasibility tolerance of presolve decisions (scaled by `1 + |value|`).
const FEAS_TOL: f64 = 1e-7;
/// Margin by which implied continuous bounds are loosened, so rounding never cuts a point.
const BOUND_MARGIN: f64 = 1e-7;
/// A tightening smaller than this (scaled by `1 + |bound|`) does not count as progress.
const MIN_PROGRESS: f64 = 1e-6;

/// One `Σ aⱼ xⱼ ≤ b` row of the propagator (an equality row gives two).
#[derive(Clone, Debug)]
struct LeRow {
    terms: Vec<(usize, f64)>,
    rhs: f64,
}

/// Activity bounds of a row: finite part and the number of infinite contributions.
#[derive(Clone, Copy, Debug)]
struct Activity {
    finite: f64,
    n_inf: usize,
}

/// Smallest value of `a · v` over `v ∈ [lo, hi]`.
pub(crate) fn min_contribution(a: f64, lo: f64, hi: f64) -> f64 {
    if a > 0.0 { a * lo } else { a * hi }
}

fn max_contribution(a: f64, lo: f64, hi: f64) -> f64 {
    if a > 0.0 { a * hi } else { a * lo }
}

fn activity(terms: &[(usize, f64)], lo: &[f64], hi: &[f64], max: bool) -> Activity {
    let mut act = Activity {
        finite: 0.0,
        n_inf: 0,
    };
    for &(j, a) in terms {
        let c = if max {
            max_contribution(a, lo[j], hi[j])
        } else {
            min_contribution(a, lo[j], hi[j])
        };
        if c.is_finite() {
            act.finite += c;
        } else {
            act.n_inf += 1;
        }
    }
    act
}

/// A row's terms by variable index and its right-hand side less the constant part.
fn indexed(row: &Row) -> (Vec<(usize, f64)>, f64) {
    let terms = row
        .expr
        .terms()
        .iter()
        .map(|(v, c)| (v.index(), *c))
        .collect();
    (terms, row.rhs - row.expr.constant_part())
}

/// Interval bound propagation over the linear rows of a model.
#[derive(Clone, Debug)]
pub struct Propagator {
    rows: Vec<LeRow>,
    binary: Vec<bool>,
}

impl Propagator {
    /// Collects the linear rows of `model` (cones are not propagated).
    pub fn new(model: &Model) -> Self {
        let mut rows = Vec::with_capacity(model.rows.len());
        for row in &model.rows {
            let (terms, rhs) = indexed(row);
            if row.sense == Sense::Eq {
                rows.push(LeRow {
                    terms: terms.iter().map(|(j, a)| (*j, -a)).collect(),
                    rhs: -rhs,
                });
            }
            rows.push(LeRow { terms, rhs });
        }
        let binary = model
            .vars
            .iter()
            .map(|v| v.kind == VarKind::Binary)
            .collect();
        Self { rows, binary }
    }

    /// Tightens `lo`/`hi` in place for at most `max_passes` sweeps over the rows; binaries are
    /// rounded to {0, 1}. Returns `false` when the bounds become empty (no feasible point).
    pub fn propagate(&self, lo: &mut [f64], hi: &mut [f64], max_passes: usize) -> bool {
        for _ in 0..max_passes {
            let mut changed = false;
            for row in &self.rows {
                match self.propagate_row(row, lo, hi) {
                    None => return false,
                    Some(c) => changed |= c,
                }
            }
            if !changed {
                break;
            }
        }
        true
    }

    /// One row; `None` when infeasible, otherwise whether a bound moved.
    fn propagate_row(&self, row: &LeRow, lo: &mut [f64], hi: &mut [f64]) -> Option<bool> {
        let act = activity(&row.terms, lo, hi, false);
        if act.n_inf == 0 && act.finite > row.rhs + FEAS_TOL * (1.0 + row.rhs.abs()) {
            return None;
        }
        if act.n_inf > 1 {
            return Some(false);
        }
        let mut changed = false;
        for &(k, a) in &row.terms {
            let own = min_contribution(a, lo[k], hi[k]);
            let rest = match (act.n_inf, own.is_finite()) {
                (0, _) => act.finite - own,
                (1, false) => act.finite,
                _ => continue,
            };
            let limit = (row.rhs - rest) / a;
            if !limit.is_finite() {
                continue;
            }
            if a > 0.0 {
                let new_hi = if self.binary[k] {
                    (limit + 1e-6).floor()
                } else {
                    limit + BOUND_MARGIN * (1.0 + limit.abs())
                };
                if new_hi < hi[k] - MIN_PROGRESS * (1.0 + hi[k].abs().min(1e12)) {
                    hi[k] = new_hi;
                    changed = true;
                }
            } else {
                let new_lo = if self.binary[k] {
                    (limit - 1e-6).ceil()
                } else {
                    limit - BOUND_MARGIN * (1.0 + limit.abs())
                };
                if new_lo > lo[k] + MIN_PROGRESS * (1.0 + lo[k].abs().min(1e12)) {
                    lo[k] = new_lo;
                    changed = true;
                }
            }
            if lo[k] > hi[k] + FEAS_TOL * (1.0 + lo[k].abs()) {
                return None;
            }
            if lo[k] > hi[k] {
                hi[k] = lo[k];
            }
        }
        Some(changed)
    }
}

/// What presolve did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PresolveStats {
    /// Binaries fixed by propagation and substituted out.
    pub fixed_binaries: usize,
    /// Rows dropped as redundant (or constant) after substitution.
    pub dropped_rows: usize,
    /// Big-M coefficients tightened.
    pub tightened_coefficients: usize,
    /// Rows lifted by a probing implication ([`lift_rows`]).
    pub lifted_rows: usize,
}

/// A reduced model and the map back to the original variables.
#[derive(Clone, Debug)]
pub struct Presolved {
    /// The reduced model.
    pub model: Model,
    /// For each original variable, its index in the reduced model, or `None` when fixed.
    pub map: Vec<Option<usize>>,
    /// For each original variable, its fixed value (meaningful where `map` is `None`).
    pub fixed: Vec<f64>,
    /// What presolve did.
    pub stats: PresolveStats,
}

impl Presolved {
    /// Expands a point of the reduced model into a point of the original model.
    pub fn expand(&self, x: &[f64]) -> Vec<f64> {
        self.map
            .iter()
            .zip(&self.fixed)
            .map(|(m, f)| m.and_then(|i| x.get(i).copied()).unwrap_or(*f))
            .collect()
    }

    /// Restricts a point of the original model to the reduced variables.
    pub fn restrict(&self, x: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.model.vars.len()];
        for (j, m) in self.map.iter().enumerate() {
            if let (Some(i), Some(v)) = (m, x.get(j)) {
                out[*i] = *v;
            }
        }
        out
    }
}

/// Substitutes fixed variables into `e`: terms over reduced indices and the new constant.
fn substitute(e: &LinExpr, map: &[Option<usize>], fixed: &[f64]) -> LinExpr {
    let mut constant = e.constant_part();
    let mut terms = Vec::with_capacity(e.terms().len());
    for (v, c) in e.terms() {
        match map[v.index()] {
            Some(i) => terms.push((VarId(u32::try_from(i).unwrap_or(u32::MAX)), *c)),
            None => constant += c * fixed[v.index()],
        }
    }
    LinExpr::from_terms(terms, constant)
}

/// Presolves `model`. With `propagate` off only variables with equal bounds are substituted.
/// `Err` carries the reason the model is infeasible.
pub fn presolve(model: &Model, propagate: bool, lift: bool) -> Result<Presolved, String> {
    let n = model.vars.len();
    let mut lo: Vec<f64> = Vec::with_capacity(n);
    let mut hi: Vec<f64> = Vec::with_capacity(n);
    for var in &model.vars {
        let (l, h) = match var.kind {
            VarKind::Binary => (
                (var.lo - 1e-9).ceil().max(0.0),
                (var.hi + 1e-9).floor().min(1.0),
            ),
            VarKind::Continuous => (var.lo, var.hi),
        };
        if l > h {
            return Err(format!("variable `{}` has empty bounds", var.name));
        }
        lo.push(l);
        hi.push(h);
    }
    if propagate && !Propagator::new(model).propagate(&mut lo, &mut hi, 20) {
        return Err("bound propagation over the rows empties a variable's bounds".into());
    }

    let mut stats = PresolveStats::default();
    let mut map = vec![None; n];
    let mut fixed = vec![0.0; n];
    let mut reduced = Model::new();
    for (j, var) in model.vars.iter().enumerate() {
        let is_fixed = match var.kind {
            VarKind::Binary => lo[j] == hi[j],
            VarKind::Continuous => var.lo == var.hi,
        };
        if is_fixed {
            fixed[j] = lo[j];
            if var.kind == VarKind::Binary {
                stats.fixed_binaries += 1;
            }
        } else {
            map[j] = Some(reduced.vars.len());
            let v = reduced.add_var(var.name.clone(), var.kind, lo[j], hi[j]);
            reduced.vars[v.index()].origin = var.origin;
        }
    }
    let rlo: Vec<f64> = reduced.vars.iter().map(|v| v.lo).collect();
    let rhi: Vec<f64> = reduced.vars.iter().map(|v| v.hi).collect();

    for row in &model.rows {
        let e = substitute(&row.expr, &map, &fixed);
        let rhs = row.rhs - e.constant_part();
        let mut terms: Vec<(usize, f64)> = e.terms().iter().map(|(v, c)| (v.index(), *c)).collect();
        let tol = FEAS_TOL * (1.0 + rhs.abs());
        if row.sense == Sense::Le {
            let max = activity(&terms, &rlo, &rhi, true);
            if max.n_inf == 0 && max.finite <= rhs {
                stats.dropped_rows += 1;
                continue;
            }
        }
        let min = activity(&terms, &rlo, &rhi, false);
        if terms.is_empty() || (row.sense == Sense::Le && min.n_inf == 0 && min.finite > rhs + tol)
        {
            let ok = match row.sense {
                Sense::Le => terms.is_empty() && 0.0 <= rhs + tol,
                Sense::Eq => rhs.abs() <= tol,
            };
            if !ok {
                return Err(format!("row `{}` cannot be satisfied", row.name));
            }
            stats.dropped_rows += 1;
            continue;
        }
        let mut rhs = rhs;
        if row.sense == Sense::Le {
            stats.tightened_coefficients +=
                tighten_big_m(&mut terms, &mut rhs, &rlo, &rhi, &reduced);
        }
        let expr = LinExpr::from_terms(
            terms
                .into_iter()
                .map(|(i, c)| (VarId(u32::try_from(i).unwrap_or(u32::MAX)), c)),
            0.0,
        );
        reduced.add_row(row.name.clone(), row.origin.clone(), expr, row.sense, rhs);
    }

    if propagate && lift {
        stats.lifted_rows = lift_rows(&mut reduced);
    }

    for cone in &model.cones {
        let t = substitute(&cone.t, &map, &fixed);
        let xs: Vec<LinExpr> = cone
            .xs
            .iter()
            .map(|x| substitute(x, &map, &fixed))
            .collect();
        if t.terms().is_empty() && xs.iter().all(|x| x.terms().is_empty()) {
            let norm = xs
                .iter()
                .map(|x| x.constant_part().powi(2))
                .sum::<f64>()
                .sqrt();
            if norm > t.constant_part() + FEAS_TOL * (1.0 + norm) {
                return Err(format!("cone `{}` cannot be satisfied", cone.name));
            }
            stats.dropped_rows += 1;
            continue;
        }
        reduced.add_cone(cone.name.clone(), cone.origin.clone(), t, xs);
    }

    let mut linear = substitute(&model.objective.linear, &map, &fixed);
    for &(a, b, q) in &model.objective.quadratic {
        match (map[a.index()], map[b.index()]) {
            (Some(i), Some(k)) => reduced.objective.quadratic.push((
                VarId(u32::try_from(i.min(k)).unwrap_or(u32::MAX)),
                VarId(u32::try_from(i.max(k)).unwrap_or(u32::MAX)),
                q,
            )),
            (Some(i), None) => {
                linear.add_term(
                    VarId(u32::try_from(i).unwrap_or(u32::MAX)),
                    q * fixed[b.index()],
                );
            }
            (None, Some(k)) => {
                linear.add_term(
                    VarId(u32::try_from(k).unwrap_or(u32::MAX)),
                    q * fixed[a.index()],
                );
            }
            (None, None) => linear.add_constant(q * fixed[a.index()] * fixed[b.index()]),
        }
    }
    reduced.objective.linear = linear;
    Ok(Presolved {
        model: reduced,
        map,
        fixed,
        stats,
    })
}

/// Smallest implied slack, relative to `1 + |rhs|`, for which a row is lifted.
const LIFT_MIN: f64 = 1e-3;

/// Lifting by probing: for each binary `w`, fixing `w = 1` and propagating gives bounds that
/// every point with `w = 1` satisfies; a `≤` row whose largest activity over those bounds is
/// `rhs − δ` with `δ > 0` holds with slack δ whenever `w = 1`, so `row + δ·w ≤ rhs` is valid
/// (unchanged at `w = 0`) and cuts fractional points that spread `w` against the row. Each
/// row takes the binary of largest δ (one term per row keeps the rows short). Returns the
/// number of rows lifted.
fn lift_rows(model: &mut Model) -> usize {
    let lo: Vec<f64> = model.vars.iter().map(|v| v.lo).collect();
    let hi: Vec<f64> = model.vars.iter().map(|v| v.hi).collect();
    let prop = Propagator::new(model);
    let probes: Vec<(usize, Vec<f64>, Vec<f64>)> = (0..model.vars.len())
        .filter(|&w| model.vars[w].kind == VarKind::Binary && lo[w] < hi[w])
        .filter_map(|w| {
            let (mut l, mut h) = (lo.clone(), hi.clone());
            l[w] = 1.0;
            prop.propagate(&mut l, &mut h, 5).then_some((w, l, h))
        })
        .collect();
    let mut lifted = 0;
    for row in &mut model.rows {
        if row.sense != Sense::Le {
            continue;
        }
        let (terms, rhs) = indexed(row);
        let mut best: Option<(usize, f64)> = None;
        for (w, l, h) in &probes {
            if terms.iter().any(|&(j, _)| j == *w) {
                continue;
            }
            let max = activity(&terms, l, h, true);
            if max.n_inf > 0 {
                continue;
            }
            let delta = rhs - max.finite;
            if delta > LIFT_MIN * (1.0 + rhs.abs()) && best.is_none_or(|(_, d)| delta > d) {
                best = Some((*w, delta));
            }
        }
        if let Some((w, delta)) = best {
            row.expr.add_term(
                VarId(u32::try_from(w).unwrap_or(u32::MAX)),
                delta * (1.0 - 1e-9),
            );
            lifted += 1;
        }
    }
    lifted
}

/// Big-M coefficient tightening of `Σ aⱼ xⱼ ≤ rhs` on its binaries: when one value of a binary
/// makes the row redundant, its coefficient (and the right-hand side) shrink to the smallest
/// values that keep the row equivalent over the bounds. Returns the number of coefficients
/// changed.
fn tighten_big_m(
    terms: &mut [(usize, f64)],
    rhs: &mut f64,
    lo: &[f64],
    hi: &[f64],
    model: &Model,
) -> usize {
    let mut count = 0;
    for t in 0..terms.len() {
        let (k, a) = terms[t];
        if model.vars[k].kind != VarKind::Binary {
            continue;
        }
        let max = activity(terms, lo, hi, true);
        if max.n_inf > 0 {
            return count;
        }
        let rest = max.finite - max_contribution(a, lo[k], hi[k]);
        if a > 0.0 {
            let d = *rhs - rest;
            if d > MIN_PROGRESS * (1.0 + rhs.abs()) && d < a {
                terms[t].1 = a - d;
                *rhs -= d;
                count += 1;
            }
        } else {
            let d = *rhs - (rest + a);
            if d > MIN_PROGRESS * (1.0 + rhs.abs()) && d < -a {
                terms[t].1 = a + d;
                count += 1;
            }
        }
    }
    count
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::milp::{Role, RowOrigin};

    fn origin() -> RowOrigin {
        RowOrigin {
            role: Role::Predicate,
            node: None,
            time: None,
        }
    }

    /// p ∈ [0, 1] reachable; z ⇒ p ≥ 5 (big-M 10) cannot hold, so z is fixed to 0 and its row
    /// dropped; w ⇒ p ≤ 0.5 keeps w but its big-M shrinks from 10 to 0.5.
    #[test]
    fn fixes_unreachable_binaries_and_tightens_big_m() {
        let mut m = Model::new();
        let p = m.add_var("p", VarKind::Continuous, -10.0, 10.0);
        let u = m.add_var("u", VarKind::Continuous, 0.0, 1.0);
        let z = m.add_var("z", VarKind::Binary, 0.0, 1.0);
        let w = m.add_var("w", VarKind::Binary, 0.0, 1.0);
        m.add_row(
            "dyn",
            origin(),
            LinExpr::from_terms([(p, 1.0), (u, -1.0)], 0.0),
            Sense::Eq,
            0.0,
        );
        let e = LinExpr::from_terms([(p, -1.0), (z, 15.0)], 0.0);
        m.add_row("z_in", origin(), e, Sense::Le, 10.0);
        let e = LinExpr::from_terms([(p, 1.0), (w, 10.0)], 0.0);
        m.add_row("w_in", origin(), e, Sense::Le, 10.5);
        m.objective.linear = LinExpr::from_terms([(z, -1.0), (w, -1.0)], 0.0);
        let pre = presolve(&m, true, false).expect("feasible");
        assert_eq!(pre.map[z.index()], None);
        assert_eq!(pre.fixed[z.index()], 0.0);
        assert_eq!(pre.stats.fixed_binaries, 1);
        assert!(pre.model.rows.iter().all(|r| r.name != "z_in"));
        let w_in = pre
            .model
            .rows
            .iter()
            .find(|r| r.name == "w_in")
            .expect("kept");
        let wr = pre.map[w.index()].expect("w is free");
        let coef = w_in
            .expr
            .terms()
            .iter()
            .find(|(v, _)| v.index() == wr)
            .map(|t| t.1);
        assert!(coef.is_some_and(|c| (c - 0.5).abs() < 1e-5), "{coef:?}");
        let x = pre.expand(&pre.restrict(&[0.25, 0.25, 0.0, 1.0]));
        assert_eq!(x, vec![0.25, 0.25, 0.0, 1.0]);
    }

    /// w ⇒ y ≤ −5 and z + w ≤ 1: with w = 1 the big-M row y + 20 z ≤ 10 has slack 15, so it
    /// is lifted to y + 20 z + 15 w ≤ 10, which cuts (y, z, w) = (0, ½, ½) of the relaxation.
    #[test]
    fn probing_lifts_a_big_m_row_by_an_implied_binary() {
        let mut m = Model::new();
        let y = m.add_var("y", VarKind::Continuous, -10.0, 10.0);
        let z = m.add_var("z", VarKind::Binary, 0.0, 1.0);
        let w = m.add_var("w", VarKind::Binary, 0.0, 1.0);
        let e = LinExpr::from_terms([(y, 1.0), (z, 20.0)], 0.0);
        m.add_row("big_m", origin(), e, Sense::Le, 10.0);
        let e = LinExpr::from_terms([(y, 1.0), (w, 15.0)], 0.0);
        m.add_row("w_left", origin(), e, Sense::Le, 10.0);
        let e = LinExpr::from_terms([(z, 1.0), (w, 1.0)], 0.0);
        m.add_row("one_of", origin(), e, Sense::Le, 1.0);
        assert!(lift_rows(&mut m) >= 1);
        let row = m.rows.iter().find(|r| r.name == "big_m").expect("kept");
        let coef = |v: VarId| {
            row.expr
                .terms()
                .iter()
                .find(|(u, _)| *u == v)
                .map_or(0.0, |t| t.1)
        };
        assert!((coef(w) - 15.0).abs() < 1e-6, "{:?}", row.expr.terms());
        let lhs = |p: [f64; 3]| coef(y) * p[0] + coef(z) * p[1] + coef(w) * p[2];
        assert!(lhs([0.0, 0.5, 0.5]) > row.rhs + 1.0);
        for p in [[-5.0, 0.0, 1.0], [10.0, 0.0, 0.0], [-10.0, 1.0, 0.0]] {
            assert!(
                lhs(p) <= row.rhs + 1e-6,
                "{p:?} is feasible and must stay so"
            );
        }
    }

    #[test]
    fn propagation_detects_infeasibility() {
        let mut m = Model::new();
        let a = m.add_var("a", VarKind::Binary, 0.0, 1.0);
        let b = m.add_var("b", VarKind::Binary, 0.0, 1.0);
        let e = LinExpr::from_terms([(a, -1.0), (b, -1.0)], 0.0);
        m.add_row("both", origin(), e, Sense::Le, -2.0);
        m.add_row("not_a", origin(), LinExpr::term(a, 1.0), Sense::Le, 0.5);
        assert!(presolve(&m, true, false).is_err());
    }
}
