//! Primal heuristics: rounding with a fixed-binary polish solve, and the check of a
//! caller-supplied start.
//!
//! Consumes: a relaxation, root bounds and a point. Produces: an [`Incumbent`] when the binaries
//! of the point, fixed, leave a feasible continuous problem. Diving is done by the search itself
//! ([`crate::solve::settings::NodeSelection::BestBoundWithDives`]).

use crate::milp::{Model, Sense};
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
