//! Primal heuristics: rounding with a fixed-binary polish solve, a time-ordered
//! fix-and-propagate dive with backtracking, and the check of a caller-supplied start.
//!
//! Consumes: a relaxation, root bounds and a point. Produces: an [`Incumbent`] when the binaries
//! of the point, fixed, leave a feasible continuous problem. Depth-first dives of the tree are
//! done by the search itself ([`crate::solve::settings::NodeSelection::BestBoundWithDives`]).

use crate::milp::{Model, Sense, VarKind};
use crate::solve::presolve::Propagator;
use crate::solve::relaxation::{RelaxStatus, Relaxation};

/// A feasible point and its objective.
#[derive(Clone, Debug, PartialEq)]
pub struct Incumbent {
    /// The point.
    pub x: Vec<f64>,
    /// Its objective (including the constant).
    pub objective: f64,
}

/// Fixes every binary of `x` to its nearest value in {0, 1}, propagates, and solves the
/// remaining continuous problem. `None` when the rounded binaries are infeasible or the solve
/// fails.
pub fn polish<R: Relaxation>(
    relax: &mut R,
    root_lo: &[f64],
    root_hi: &[f64],
    binaries: &[usize],
    x: &[f64],
    propagator: Option<&Propagator>,
) -> Option<Incumbent> {
    let mut lo = root_lo.to_vec();
    let mut hi = root_hi.to_vec();
    for &j in binaries {
        let v = x.get(j).copied().unwrap_or(0.0).round().clamp(lo[j], hi[j]);
        lo[j] = v;
        hi[j] = v;
    }
    if let Some(p) = propagator {
        let (mut plo, mut phi) = (lo.clone(), hi.clone());
        if !p.propagate(&mut plo, &mut phi, 5) {
            return None;
        }
    }
    let out = relax.solve(&lo, &hi);
    if out.status != RelaxStatus::Optimal {
        return None;
    }
    let mut x = out.x;
    for &j in binaries {
        x[j] = lo[j];
    }
    Some(Incumbent {
        x,
        objective: out.objective,
    })
}

/// Objective of `model` at `x`.
pub fn objective_value(model: &Model, x: &[f64]) -> f64 {
    model.objective.linear.eval(x)
        + model
            .objective
            .quadratic
            .iter()
            .map(|(a, b, q)| q * x[a.index()] * x[b.index()])
            .sum::<f64>()
}

/// Whether `x` satisfies the bounds, integrality, rows and cones of `model` within `tol`
/// (scaled by `1 + |rhs|`).
pub fn is_feasible(model: &Model, x: &[f64], tol: f64) -> bool {
    if x.len() != model.vars.len() || x.iter().any(|v| !v.is_finite()) {
        return false;
    }
    let bounds = model.vars.iter().zip(x).all(|(var, v)| {
        let integral = var.kind != crate::milp::VarKind::Binary || (v - v.round()).abs() <= tol;
        integral
            && *v >= var.lo - tol * (1.0 + var.lo.abs())
            && *v <= var.hi + tol * (1.0 + var.hi.abs())
    });
    let rows = model.rows.iter().all(|r| {
        let lhs = r.expr.eval(x);
        let t = tol * (1.0 + r.rhs.abs());
        match r.sense {
            Sense::Le => lhs <= r.rhs + t,
            Sense::Eq => (lhs - r.rhs).abs() <= t,
        }
    });
    let cones = model.cones.iter().all(|c| {
        let t = c.t.eval(x);
        let norm = c.xs.iter().map(|e| e.eval(x).powi(2)).sum::<f64>().sqrt();
        norm <= t + tol * (1.0 + t.abs())
    });
    bounds && rows && cones
}

/// The binaries of `model` as (index, time) sorted by time, then index: the order in which
/// [`fix_and_propagate`] decides them. Binaries without a time step in their
/// [`crate::milp::VarOrigin`] come last.
pub fn time_order(model: &Model) -> Vec<(usize, u32)> {
    let mut order: Vec<(usize, u32)> = model
        .vars
        .iter()
        .enumerate()
        .filter(|(_, v)| v.kind == VarKind::Binary)
        .map(|(j, v)| (j, v.origin.and_then(|o| o.time).unwrap_or(u32::MAX)))
        .collect();
    order.sort_by_key(|&(j, t)| (t, j));
    order
}

/// Work limits and value choice of [`fix_and_propagate`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiveBudget {
    /// Relaxation solves (one after each time step's decisions).
    pub solves: u64,
    /// Propagation calls (one per decision).
    pub propagations: u64,
    /// A binary is tried at 1 first unless its relaxed value is below this.
    pub up_from: f64,
}

/// One decision of the dive and the state before it.
struct Decision {
    k: usize,
    value: f64,
    flipped: bool,
    lo: Vec<f64>,
    hi: Vec<f64>,
    hint: Vec<f64>,
}

impl Decision {
    /// The decision `value` for `order[k]` with the dive's state before it.
    fn before(k: usize, value: f64, flipped: bool, lo: &[f64], hi: &[f64], hint: &[f64]) -> Self {
        Self {
            k,
            value,
            flipped,
            lo: lo.to_vec(),
            hi: hi.to_vec(),
            hint: hint.to_vec(),
        }
    }
}

/// The value a dive tries first for a binary whose relaxed value is `v`: 1 unless `v` is
/// below `up_from` (a 1 commits a visit and propagation fixes its neighbours).
fn preferred(v: f64, up_from: f64) -> f64 {
    if v >= up_from { 1.0 } else { 0.0 }
}

/// Fix-and-propagate: decides the binaries in `order` (time order, see [`time_order`]) one at
/// a time, trying first the value suggested by the relaxed point `hint`, propagating the rows
/// after each decision; after the last decision of each time step the relaxation is solved
/// (its point becomes the new hint). An empty propagation or an infeasible relaxation flips
/// the last decision; when both values failed the dive backtracks. Returns the incumbent and
/// the relaxation solves used, `None` when the budget runs out first or a solve meets the
/// relaxation's deadline ([`RelaxStatus::TimeLimit`]: the search stops there).
pub fn fix_and_propagate<R: Relaxation>(
    relax: &mut R,
    root_lo: &[f64],
    root_hi: &[f64],
    order: &[(usize, u32)],
    hint: &[f64],
    propagator: &Propagator,
    budget: DiveBudget,
) -> (Option<Incumbent>, u64) {
    let mut lo = root_lo.to_vec();
    let mut hi = root_hi.to_vec();
    let mut x = hint.to_vec();
    let mut stack: Vec<Decision> = Vec::new();
    let mut solves = 0u64;
    let mut props = 0u64;
    let mut k = 0usize;
    let mut dirty = true;
    let mut last_time: Option<u32> = None;
    let apply = |j: usize, v: f64, lo: &mut Vec<f64>, hi: &mut Vec<f64>, props: &mut u64| {
        lo[j] = v;
        hi[j] = v;
        *props += 1;
        propagator.propagate(lo, hi, 20)
    };
    loop {
        while k < order.len() && lo[order[k].0] >= hi[order[k].0] {
            k += 1;
        }
        let next_time = order.get(k).map(|&(_, t)| t);
        if dirty && (k == order.len() || next_time != last_time) {
            if solves >= budget.solves {
                return (None, solves);
            }
            solves += 1;
            let out = relax.solve(&lo, &hi);
            if out.status == RelaxStatus::TimeLimit {
                return (None, solves);
            }
            if out.status == RelaxStatus::Optimal {
                dirty = false;
                if k == order.len() {
                    let mut point = out.x;
                    for &(j, _) in order {
                        point[j] = lo[j];
                    }
                    return (
                        Some(Incumbent {
                            x: point,
                            objective: out.objective,
                        }),
                        solves,
                    );
                }
                x = out.x;
                continue;
            }
        } else {
            let Some(&(j, t)) = order.get(k) else {
                return (None, solves);
            };
            if props >= budget.propagations {
                return (None, solves);
            }
            let value = preferred(x[j], budget.up_from);
            stack.push(Decision::before(k, value, false, &lo, &hi, &x));
            dirty = true;
            last_time = Some(t);
            if apply(j, value, &mut lo, &mut hi, &mut props) {
                continue;
            }
        }
        loop {
            let Some(d) = stack.pop() else {
                return (None, solves);
            };
            lo = d.lo;
            hi = d.hi;
            x = d.hint;
            k = d.k;
            if d.flipped || props >= budget.propagations {
                continue;
            }
            let (j, t) = order[k];
            let value = 1.0 - d.value;
            stack.push(Decision::before(k, value, true, &lo, &hi, &x));
            dirty = true;
            last_time = Some(t);
            if apply(j, value, &mut lo, &mut hi, &mut props) {
                break;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::time_order;
    use crate::milp::{Model, Stands, VarKind, VarOrigin};

    #[test]
    fn time_order_reads_the_origin_not_the_name() {
        let mut m = Model::new();
        let at = |t| VarOrigin::at(Stands::Auxiliary, Some(t));
        m.add_var_from("z_t0", VarKind::Binary, (0.0, 1.0), at(7));
        m.add_var("x", VarKind::Continuous, 0.0, 1.0);
        m.add_var_from("z_t9", VarKind::Binary, (0.0, 1.0), at(2));
        m.add_var("b_t1", VarKind::Binary, 0.0, 1.0);
        m.add_var_from("w", VarKind::Binary, (0.0, 1.0), at(2));
        assert_eq!(time_order(&m), vec![(2, 2), (4, 2), (0, 7), (3, u32::MAX)]);
    }
}
