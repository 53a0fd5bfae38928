//! Evaluating a point against a model: bounds, integrality, rows and cones.
//!
//! Consumes: a [`Model`] and one value per variable. Produces: the list of violated constraints
//! with the amount of violation, in model order (variables, rows, cones). Used by tests and to
//! debug encodings without a solver.

use crate::milp::{Model, Sense, VarKind};

/// A constraint a point violates.
#[derive(Clone, Debug, PartialEq)]
pub struct Violation {
    /// The variable, row or cone name.
    pub name: String,
    /// By how much (always > the tolerance).
    pub amount: f64,
}

/// Every bound, integrality, row and cone that `x` violates by more than `tol`.
///
/// A point with fewer values than the model has variables violates a pseudo-constraint named
/// `#values`.
pub fn check_point(model: &Model, x: &[f64], tol: f64) -> Vec<Violation> {
    let mut out = Vec::new();
    if x.len() < model.vars.len() {
        out.push(Violation {
            name: "#values".into(),
            amount: (model.vars.len() - x.len()) as f64,
        });
        return out;
    }
    let mut push = |name: &str, amount: f64| {
        if amount > tol {
            out.push(Violation {
                name: name.to_string(),
                amount,
            });
        }
    };
    for (v, val) in model.vars.iter().zip(x) {
        push(&v.name, (v.lo - val).max(val - v.hi));
        if v.kind == VarKind::Binary {
            push(&v.name, (val - val.round()).abs());
        }
    }
    for r in &model.rows {
        let lhs = r.expr.eval(x);
        let amount = match r.sense {
            Sense::Le => lhs - r.rhs,
            Sense::Eq => (lhs - r.rhs).abs(),
        };
        push(&r.name, amount);
    }
    for c in &model.cones {
        let norm = c.xs.iter().map(|e| e.eval(x).powi(2)).sum::<f64>().sqrt();
        push(&c.name, norm - c.t.eval(x));
    }
    out
}
