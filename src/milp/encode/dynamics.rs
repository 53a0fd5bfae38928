//! The relay's dynamics over the horizon and the objective.
//!
//! Consumes: Ā₀, B̄₀, C₀, D₀, x₀^ℓ, the bounds and the objective option. Produces: the variables
//! u^j (j = ℓ..ℓ+N−1, bounded by the input bounds), x^j and y^j (j = ℓ+1..ℓ+N, x bounded by the
//! state bounds), the rows `dyn_x{j}[k]`: x^j = Ā x^{j−1} + B̄ u^{j−1} (x^ℓ a constant) and
//! `out_y{j}[k]`: y^j = C x^j + D u^j, and the objective Σ weight·term: effort (weighted 1-, 2-
//! or ∞-norm epigraphs), quadratic forms of the planned states and inputs, and the robustness
//! variable. With feedthrough (D ≠ 0) the inputs run to j = ℓ+N and y^ℓ = C x^ℓ + D u^ℓ is
//! planned too.

use std::collections::BTreeMap;

use super::formula::Enc;
use super::{Norm, Term, bug, time};
use crate::diag::Diagnostic;
use crate::milp::{LinExpr, Role, RowOrigin, Sense, Stands, VarId, VarKind, VarOrigin};

fn origin(role: Role, j: usize) -> RowOrigin {
    RowOrigin {
        role,
        node: None,
        time: time(j),
    }
}

impl Enc<'_> {
    /// Variables and rows of the dynamics.
    pub(crate) fn add_dynamics(&mut self) {
        let (ell, n) = (self.setup.ell, self.setup.n);
        let relay = self.setup.relay;
        let (a, b, c) = (self.input.a_d, self.input.b_d, &relay.model.c);
        for q in 0..self.setup.input_steps() {
            let j = ell + q;
            let u: Vec<VarId> = relay
                .input_bounds
                .iter()
                .enumerate()
                .map(|(k, r)| {
                    let origin = VarOrigin::at(Stands::Input, time(j)).part(k);
                    let name = format!("u{j}({k})");
                    (self.model).add_var_from(name, VarKind::Continuous, (r.lo, r.hi), origin)
                })
                .collect();
            self.u.push(u);
        }
        if self.setup.feedthrough() {
            let cx0 = c * self.input.x0;
            let y = self.output_vars(ell, &[], &cx0);
            self.y.push(y);
        }
        for q in 1..=n {
            let j = ell + q;
            let x: Vec<VarId> = relay
                .state_bounds
                .iter()
                .enumerate()
                .map(|(k, r)| {
                    let origin = VarOrigin::at(Stands::State, time(j)).part(k);
                    let name = format!("x{j}({k})");
                    (self.model).add_var_from(name, VarKind::Continuous, (r.lo, r.hi), origin)
                })
                .collect();
            for (i, xi) in x.iter().enumerate() {
                let mut e = LinExpr::term(*xi, 1.0);
                let mut rhs = 0.0;
                for m in 0..a.ncols() {
                    match q {
                        1 => rhs += a[(i, m)] * self.input.x0[m],
                        _ => e.add_term(self.x[q - 2][m], -a[(i, m)]),
                    }
                }
                for (m, um) in self.u[q - 1].iter().enumerate() {
                    e.add_term(*um, -b[(i, m)]);
                }
                self.model.add_row(
                    format!("dyn_x{j}({i})"),
                    origin(Role::Dynamics, j),
                    e,
                    Sense::Eq,
                    rhs,
                );
            }
            let zero = nalgebra::DVector::zeros(c.nrows());
            let y = self.output_vars(j, &x, &zero);
            self.x.push(x);
            self.y.push(y);
        }
    }

    /// The output variables y^j with rows y^j − C x^j − D u^j = `known` (C x^ℓ at j = ℓ, where
    /// the state is a constant and `x` is empty).
    fn output_vars(&mut self, j: usize, x: &[VarId], known: &nalgebra::DVector<f64>) -> Vec<VarId> {
        let relay = self.setup.relay;
        let (c, d) = (&relay.model.c, &relay.model.d);
        let u = self.u.get(j - self.setup.ell).cloned().unwrap_or_default();
        let y: Vec<VarId> = (0..c.nrows())
            .map(|k| {
                self.model.add_var_from(
                    format!("y{j}({k})"),
                    VarKind::Continuous,
                    (f64::NEG_INFINITY, f64::INFINITY),
                    VarOrigin::at(Stands::Output, time(j)).part(k),
                )
            })
            .collect();
        for (k, yk) in y.iter().enumerate() {
            let mut e = LinExpr::term(*yk, 1.0);
            for (m, xm) in x.iter().enumerate() {
                e.add_term(*xm, -c[(k, m)]);
            }
            if self.setup.feedthrough() {
                for (m, um) in u.iter().enumerate() {
                    e.add_term(*um, -d[(k, m)]);
                }
            }
            self.model.add_row(
                format!("out_y{j}({k})"),
                origin(Role::Dynamics, j),
                e,
                Sense::Eq,
                known[k],
            );
        }
        y
    }

    /// The objective Σ weightᵢ · termᵢ and the epigraph rows and cones of its effort terms.
    pub(crate) fn add_objective(&mut self) -> Result<(), Diagnostic> {
        let terms = self.objective.terms.clone();
        let efforts = terms
            .iter()
            .filter(|t| matches!(t.term, Term::Effort { .. }))
            .count();
        let mut linear = LinExpr::new();
        let mut quad: BTreeMap<(VarId, VarId), f64> = BTreeMap::new();
        for (i, t) in terms.iter().enumerate() {
            match &t.term {
                Term::Effort { norm, weights } => {
                    // Several effort terms need distinct epigraph names.
                    let tag = if efforts > 1 {
                        format!("e{i}_")
                    } else {
                        String::new()
                    };
                    self.effort(*norm, weights, t.weight, &tag, &mut linear);
                }
                Term::Quadratic { q, r } => {
                    let xs = self.x.clone();
                    let us = self.u.clone();
                    for x in &xs {
                        add_form(&mut quad, x, q, t.weight);
                    }
                    for u in &us {
                        add_form(&mut quad, u, r, t.weight);
                    }
                }
                Term::Robustness(_) => {
                    let r = self
                        .rob
                        .ok_or_else(|| bug("robustness objective without its variable".into()))?;
                    linear.add_term(r.var, t.weight);
                }
            }
        }
        self.model.objective.linear = linear;
        self.model.objective.quadratic = quad
            .into_iter()
            .filter(|(_, c)| *c != 0.0)
            .map(|((a, b), c)| (a, b, c))
            .collect();
        Ok(())
    }

    /// `weight · Σⱼ ‖diag(w) u^j‖` with its epigraph variables, added to `obj`.
    fn effort(&mut self, norm: Norm, weights: &[f64], weight: f64, tag: &str, obj: &mut LinExpr) {
        let ell = self.setup.ell;
        let w = |k: usize| weights.get(k).copied().unwrap_or(1.0);
        for (q, u) in self.u.clone().iter().enumerate() {
            let j = ell + q;
            let o = origin(Role::Objective, j);
            let live: Vec<(usize, VarId)> = u
                .iter()
                .copied()
                .enumerate()
                .filter(|(k, _)| w(*k) != 0.0)
                .collect();
            if live.is_empty() {
                continue;
            }
            match norm {
                Norm::L1 => {
                    for (k, uk) in live {
                        let s = self.model.add_var_from(
                            format!("{tag}s{j}({k})"),
                            VarKind::Continuous,
                            (0.0, f64::INFINITY),
                            VarOrigin::at(Stands::Effort, time(j)).part(k),
                        );
                        self.abs_rows(&format!("{tag}obj_u{j}({k})"), &o, uk, 1.0, s);
                        obj.add_term(s, weight * w(k));
                    }
                }
                Norm::LInf => {
                    let t = self.model.add_var_from(
                        format!("{tag}s{j}"),
                        VarKind::Continuous,
                        (0.0, f64::INFINITY),
                        VarOrigin::at(Stands::Effort, time(j)),
                    );
                    for (k, uk) in live {
                        self.abs_rows(&format!("{tag}obj_u{j}({k})"), &o, uk, w(k), t);
                    }
                    obj.add_term(t, weight);
                }
                Norm::L2 => {
                    let t = self.model.add_var_from(
                        format!("{tag}s{j}"),
                        VarKind::Continuous,
                        (0.0, f64::INFINITY),
                        VarOrigin::at(Stands::Effort, time(j)),
                    );
                    let xs = live
                        .iter()
                        .map(|(k, uk)| LinExpr::term(*uk, w(*k)))
                        .collect();
                    self.model
                        .add_cone(format!("{tag}obj_u{j}"), o, LinExpr::term(t, 1.0), xs);
                    obj.add_term(t, weight);
                }
            }
        }
    }

    /// s ≥ w·u and s ≥ −w·u.
    fn abs_rows(&mut self, name: &str, o: &RowOrigin, u: VarId, w: f64, s: VarId) {
        for (sign, tag) in [(1.0, "_p"), (-1.0, "_n")] {
            self.model.add_row(
                format!("{name}{tag}"),
                o.clone(),
                LinExpr::from_terms([(u, sign * w), (s, -1.0)], 0.0),
                Sense::Le,
                0.0,
            );
        }
    }
}

/// Adds `weight · vᵀ M v` to the quadratic terms (i ≤ j pairs, off-diagonal entries doubled).
fn add_form(
    quad: &mut BTreeMap<(VarId, VarId), f64>,
    v: &[VarId],
    m: &nalgebra::DMatrix<f64>,
    weight: f64,
) {
    for (a, va) in v.iter().enumerate() {
        for (b, vb) in v.iter().enumerate().skip(a) {
            let c = if a == b {
                m[(a, a)]
            } else {
                m[(a, b)] + m[(b, a)]
            };
            if c != 0.0 {
                let key = if va <= vb { (*va, *vb) } else { (*vb, *va) };
                *quad.entry(key).or_insert(0.0) += weight * c;
            }
        }
    }
}
