//! Hand-made models for tests and benchmarks, shaped like the relay's planning problem.
//!
//! Consumes: a [`RelayLike`] description. Produces: a [`Model`] — a double integrator over
//! `steps` steps in 1-D or 2-D, box regions to revisit (`G F[0,window] region` with one binary
//! per region and step and big-M rows derived from the position bounds), a 1-norm effort
//! objective and, optionally, second-order speed cones.

use crate::milp::{LinExpr, Model, Role, RowOrigin, Sense, VarId, VarKind};

/// Parameters of [`relay_like`].
#[derive(Clone, Debug, PartialEq)]
pub struct RelayLike {
    /// Number of time steps N (states at 0..=N, inputs at 0..N).
    pub steps: usize,
    /// Spatial dimension: 1 or 2 (other values are clamped into this range).
    pub dims: usize,
    /// Each region must be visited at least once in every window of `window + 1` steps.
    pub window: usize,
    /// Number of regions (placed evenly on a circle, or alternately left and right in 1-D).
    pub regions: usize,
    /// Distance of the region centres from the start.
    pub radius: f64,
    /// Half-width of the box regions.
    pub half_width: f64,
    /// Bound on each input component.
    pub max_input: f64,
    /// Bound on the speed `‖v‖₂` as a second-order cone per step (2-D only); `None` bounds
    /// each velocity component by the position bound instead.
    pub max_speed: Option<f64>,
    /// Bound on each position component.
    pub arena: f64,
}

impl Default for RelayLike {
    fn default() -> Self {
        Self {
            steps: 8,
            dims: 2,
            window: 6,
            regions: 2,
            radius: 3.0,
            half_width: 1.0,
            max_input: 1.0,
            max_speed: Some(2.0),
            arena: 10.0,
        }
    }
}

fn origin(role: Role, time: usize) -> RowOrigin {
    RowOrigin {
        role,
        node: None,
        time: u32::try_from(time).ok(),
    }
}

/// Builds the relay-like model described by `p`.
pub fn relay_like(p: &RelayLike) -> Model {
    let mut m = Model::new();
    let dims = p.dims.clamp(1, 2);
    let n = p.steps;
    let mut pos: Vec<Vec<VarId>> = Vec::with_capacity(n + 1);
    let mut vel: Vec<Vec<VarId>> = Vec::with_capacity(n + 1);
    let mut inp: Vec<Vec<VarId>> = Vec::with_capacity(n);
    let vbound = if dims == 2 {
        p.max_speed.unwrap_or(p.arena)
    } else {
        p.arena
    };
    for k in 0..=n {
        let fixed = k == 0;
        let (plo, phi) = if fixed {
            (0.0, 0.0)
        } else {
            (-p.arena, p.arena)
        };
        let (vlo, vhi) = if fixed { (0.0, 0.0) } else { (-vbound, vbound) };
        pos.push(
            (0..dims)
                .map(|d| m.add_var(format!("p{k}[{d}]"), VarKind::Continuous, plo, phi))
                .collect(),
        );
        vel.push(
            (0..dims)
                .map(|d| m.add_var(format!("v{k}[{d}]"), VarKind::Continuous, vlo, vhi))
                .collect(),
        );
        if k < n {
            inp.push(
                (0..dims)
                    .map(|d| {
                        m.add_var(
                            format!("u{k}[{d}]"),
                            VarKind::Continuous,
                            -p.max_input,
                            p.max_input,
                        )
                    })
                    .collect(),
            );
        }
    }
    for k in 0..n {
        for d in 0..dims {
            let e = LinExpr::from_terms(
                [
                    (pos[k + 1][d], 1.0),
                    (pos[k][d], -1.0),
                    (vel[k][d], -1.0),
                    (inp[k][d], -0.5),
                ],
                0.0,
            );
            m.add_row(
                format!("dyn_p{k}[{d}]"),
                origin(Role::Dynamics, k),
                e,
                Sense::Eq,
                0.0,
            );
            let e = LinExpr::from_terms(
                [(vel[k + 1][d], 1.0), (vel[k][d], -1.0), (inp[k][d], -1.0)],
                0.0,
            );
            m.add_row(
                format!("dyn_v{k}[{d}]"),
                origin(Role::Dynamics, k),
                e,
                Sense::Eq,
                0.0,
            );
        }
    }
    if dims == 2 {
        if let Some(s) = p.max_speed {
            for (k, v) in vel.iter().enumerate().skip(1) {
                let xs = v.iter().map(|&x| LinExpr::term(x, 1.0)).collect();
                m.add_cone(
                    format!("speed{k}"),
                    origin(Role::Bound, k),
                    LinExpr::constant(s),
                    xs,
                );
            }
        }
    }
    for r in 0..p.regions {
        let angle = 2.0 * std::f64::consts::PI * r as f64 / p.regions.max(1) as f64;
        let centre: Vec<f64> = if dims == 2 {
            vec![p.radius * angle.cos(), p.radius * angle.sin()]
        } else {
            vec![if r % 2 == 0 { p.radius } else { -p.radius }]
        };
        let z: Vec<VarId> = (0..=n)
            .map(|k| m.add_var(format!("z{r}_{k}"), VarKind::Binary, 0.0, 1.0))
            .collect();
        for k in 0..=n {
            for d in 0..dims {
                let hi = centre[d] + p.half_width;
                let lo = centre[d] - p.half_width;
                let m_hi = p.arena - hi;
                let m_lo = p.arena + lo;
                let e = LinExpr::from_terms([(pos[k][d], 1.0), (z[k], m_hi)], 0.0);
                m.add_row(
                    format!("in{r}_{k}[{d}]hi"),
                    origin(Role::Predicate, k),
                    e,
                    Sense::Le,
                    hi + m_hi,
                );
                let e = LinExpr::from_terms([(pos[k][d], -1.0), (z[k], m_lo)], 0.0);
                m.add_row(
                    format!("in{r}_{k}[{d}]lo"),
                    origin(Role::Predicate, k),
                    e,
                    Sense::Le,
                    -lo + m_lo,
                );
            }
        }
        for t in 0..=n.saturating_sub(p.window) {
            let last = (t + p.window).min(n);
            let e = LinExpr::from_terms((t..=last).map(|k| (z[k], -1.0)), 0.0);
            m.add_row(
                format!("visit{r}_{t}"),
                origin(Role::Window, t),
                e,
                Sense::Le,
                -1.0,
            );
        }
    }
    for (k, u) in inp.iter().enumerate() {
        for (d, &x) in u.iter().enumerate() {
            let w = m.add_var(format!("w{k}[{d}]"), VarKind::Continuous, 0.0, p.max_input);
            let up = LinExpr::from_terms([(x, 1.0), (w, -1.0)], 0.0);
            m.add_row(
                format!("abs{k}[{d}]+"),
                origin(Role::Objective, k),
                up,
                Sense::Le,
                0.0,
            );
            let down = LinExpr::from_terms([(x, -1.0), (w, -1.0)], 0.0);
            m.add_row(
                format!("abs{k}[{d}]-"),
                origin(Role::Objective, k),
                down,
                Sense::Le,
                0.0,
            );
            m.objective.linear.add_term(w, 1.0);
        }
    }
    m
}
