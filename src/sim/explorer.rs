//! One explorer: its true plant, its disturbance stream, its reset observer and its controller.
//!
//! Consumes: an [`ExplorerSetup`], the goal x_g and the sampling period. Produces: the explorer's
//! state, estimate and outputs sample by sample.
//!
//! **Observer and controller.** The estimate follows ẋ̂ = −Ae₂ + Bu with e₂ = x_g − x̂ and
//! u = Ke₂, K = BᵀP, so ė₂ = A_cl e₂ with A_cl = A − BBᵀP; [`Explorer::reset_estimate`] sets
//! x̂ = x (service or goal region).
//!
//! **Linear plant, exact step.** Over one sample the disturbance d is held, so
//! z = [x; e₂; d] obeys ż = Mz with
//! M = [[A, BK, I], [0, A_cl, 0], [0, 0, 0]], and z(T_s) = e^{MT_s} z(0) exactly
//! ([`LinearStep`], computed once per explorer).
//!
//! **Unicycle plant.** The state is (x, y, θ, v) with inputs (a, ω): ẋ = v cos θ + d₁,
//! ẏ = v sin θ + d₂, θ̇ = ω, v̇ = a. The desired planar acceleration is w = Ke₂ + (d₃, d₄) (the
//! velocity disturbance enters the flat acceleration), and dynamic feedback linearisation gives
//! a = w·(cos θ, sin θ), ω = w·(−sin θ, cos θ)/v̄ where v̄ is v with its magnitude floored at
//! v_min (sign kept, v̄ = v_min at v = 0). For |v| ≥ v_min the flat state (x, y, v cos θ,
//! v sin θ) follows the double integrator exactly. The sample is integrated with a fixed number
//! of classical RK4 substeps; e₂ along the substeps is propagated exactly by e^{A_cl h/2}.
//! The initial heading is that of the initial velocity, or towards the goal when the initial
//! velocity is zero.

use nalgebra::{DMatrix, DVector};

use super::rng::Xoshiro256;
use super::setup::ExplorerSetup;
use crate::diag::{Diagnostic, codes};
use crate::ir::Plant;

/// The exact sample map of the linear plant with its observer: (x, e₂, d) ↦ (x⁺, e₂⁺).
#[derive(Clone, Debug, PartialEq)]
pub struct LinearStep {
    /// ∂x⁺/∂x = e^{AT_s}.
    pub xx: DMatrix<f64>,
    /// ∂x⁺/∂e₂.
    pub xe: DMatrix<f64>,
    /// ∂x⁺/∂d.
    pub xd: DMatrix<f64>,
    /// Φ = e^{A_cl T_s}.
    pub ee: DMatrix<f64>,
}

impl LinearStep {
    /// The exact map for ẋ = Ax + BKe₂ + d, ė₂ = (A − BK)e₂, ḋ = 0 over `ts` seconds.
    pub fn new(a: &DMatrix<f64>, b: &DMatrix<f64>, k: &DMatrix<f64>, ts: f64) -> Self {
        let m = a.nrows();
        let bk = b * k;
        let acl = a - &bk;
        let mut big = DMatrix::<f64>::zeros(3 * m, 3 * m);
        big.view_mut((0, 0), (m, m)).copy_from(a);
        big.view_mut((0, m), (m, m)).copy_from(&bk);
        big.view_mut((0, 2 * m), (m, m))
            .copy_from(&DMatrix::identity(m, m));
        big.view_mut((m, m), (m, m)).copy_from(&acl);
        let e = (big * ts).exp();
        Self {
            xx: e.view((0, 0), (m, m)).into_owned(),
            xe: e.view((0, m), (m, m)).into_owned(),
            xd: e.view((0, 2 * m), (m, m)).into_owned(),
            ee: e.view((m, m), (m, m)).into_owned(),
        }
    }

    /// Applies the map.
    pub fn apply(
        &self,
        x: &DVector<f64>,
        e2: &DVector<f64>,
        d: &DVector<f64>,
    ) -> (DVector<f64>, DVector<f64>) {
        (&self.xx * x + &self.xe * e2 + &self.xd * d, &self.ee * e2)
    }
}

/// The unicycle's physical state.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Unicycle {
    px: f64,
    py: f64,
    theta: f64,
    v: f64,
}

impl Unicycle {
    fn flat(&self) -> DVector<f64> {
        DVector::from_vec(vec![
            self.px,
            self.py,
            self.v * self.theta.cos(),
            self.v * self.theta.sin(),
        ])
    }

    fn deriv(&self, w: [f64; 2], dp: [f64; 2], v_min: f64) -> [f64; 4] {
        let (s, c) = self.theta.sin_cos();
        let v_reg = if self.v >= 0.0 {
            self.v.max(v_min)
        } else {
            self.v.min(-v_min)
        };
        let a = w[0] * c + w[1] * s;
        let omega = (-w[0] * s + w[1] * c) / v_reg;
        [self.v * c + dp[0], self.v * s + dp[1], omega, a]
    }

    fn add(&self, k: [f64; 4], h: f64) -> Self {
        Self {
            px: self.px + h * k[0],
            py: self.py + h * k[1],
            theta: self.theta + h * k[2],
            v: self.v + h * k[3],
        }
    }
}

#[derive(Clone, Debug)]
enum PlantState {
    Linear {
        x: DVector<f64>,
        step: LinearStep,
    },
    Unicycle {
        s: Unicycle,
        half: DMatrix<f64>,
        substeps: usize,
        v_min: f64,
    },
}

/// One explorer during a run.
#[derive(Clone, Debug)]
pub struct Explorer {
    name: String,
    plant: PlantState,
    xhat: DVector<f64>,
    goal: DVector<f64>,
    c: DMatrix<f64>,
    k: DMatrix<f64>,
    phi: DMatrix<f64>,
    dbar: f64,
    rng: Xoshiro256,
    ts: f64,
}

fn is_double_integrator(a: &DMatrix<f64>, b: &DMatrix<f64>) -> bool {
    let mut ea = DMatrix::<f64>::zeros(4, 4);
    ea[(0, 2)] = 1.0;
    ea[(1, 3)] = 1.0;
    let mut eb = DMatrix::<f64>::zeros(4, 2);
    eb[(2, 0)] = 1.0;
    eb[(3, 1)] = 1.0;
    a.shape() == (4, 4) && b.shape() == (4, 2) && (a - ea).amax() < 1e-12 && (b - eb).amax() < 1e-12
}

impl Explorer {
    /// Builds explorer `index` of a setup; its disturbance stream is stream `index` of `seed`.
    /// Inconsistent shapes or non-finite entries give an error (details from
    /// [`super::SimSetup::validate`]).
    pub fn new(
        setup: &ExplorerSetup,
        goal: &DVector<f64>,
        ts: f64,
        rk4_substeps: usize,
        v_min: f64,
        seed: u64,
        index: usize,
    ) -> Result<Self, Diagnostic> {
        let m = setup.a.nrows();
        let n = setup.b.ncols();
        let shapes_agree = setup.a.shape() == (m, m)
            && setup.b.nrows() == m
            && setup.c.ncols() == m
            && setup.p.shape() == (m, m)
            && setup.x0.len() == m
            && goal.len() == m;
        let finite = [&setup.a, &setup.b, &setup.c, &setup.p]
            .iter()
            .all(|x| x.iter().all(|v| v.is_finite()))
            && ts.is_finite()
            && ts > 0.0
            && rk4_substeps > 0;
        if !shapes_agree || !finite || (setup.plant == Plant::Unicycle && n != 2) {
            return Err(Diagnostic::error(
                codes::E0651_SIM_SHAPE_MISMATCH,
                format!(
                    "explorer `{}` has matrices that disagree in size or are not finite",
                    setup.name
                ),
            )
            .with_help("validate the setup with `SimSetup::validate` for the details"));
        }
        let k = setup.gain();
        let acl = setup.closed_loop();
        let phi = (&acl * ts).exp();
        let plant = match setup.plant {
            Plant::Linear => PlantState::Linear {
                x: setup.x0.clone(),
                step: LinearStep::new(&setup.a, &setup.b, &k, ts),
            },
            Plant::Unicycle => {
                if !is_double_integrator(&setup.a, &setup.b) {
                    return Err(Diagnostic::error(
                        codes::E0652_SIM_UNICYCLE_SHAPE,
                        format!(
                            "unicycle explorer `{}` needs the planar double integrator model",
                            setup.name
                        ),
                    )
                    .with_help(
                        "use A = [0 I; 0 0], B = [0; I] over (x, y, vx, vy), or plant `linear`",
                    ));
                }
                let x0 = &setup.x0;
                let speed = x0[2].hypot(x0[3]);
                let theta = if speed > 0.0 {
                    x0[3].atan2(x0[2])
                } else {
                    (goal[1] - x0[1]).atan2(goal[0] - x0[0])
                };
                let h = ts / rk4_substeps as f64;
                PlantState::Unicycle {
                    s: Unicycle {
                        px: x0[0],
                        py: x0[1],
                        theta,
                        v: speed,
                    },
                    half: (&acl * (h / 2.0)).exp(),
                    substeps: rk4_substeps,
                    v_min,
                }
            }
        };
        Ok(Self {
            name: setup.name.clone(),
            plant,
            xhat: setup.x0.clone(),
            goal: goal.clone(),
            c: setup.c.clone(),
            k,
            phi,
            dbar: setup.dbar,
            rng: Xoshiro256::stream(seed, index),
            ts,
        })
    }

    /// The explorer's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The true state x (for the unicycle: its flat state (x, y, v cos θ, v sin θ)).
    pub fn state(&self) -> DVector<f64> {
        match &self.plant {
            PlantState::Linear { x, .. } => x.clone(),
            PlantState::Unicycle { s, .. } => s.flat(),
        }
    }

    /// The estimate x̂.
    pub fn estimate(&self) -> &DVector<f64> {
        &self.xhat
    }

    /// The true output y = Cx.
    pub fn output(&self) -> DVector<f64> {
        &self.c * self.state()
    }

    /// The estimated output ŷ = Cx̂.
    pub fn estimated_output(&self) -> DVector<f64> {
        &self.c * &self.xhat
    }

    /// The estimation error e₁ = x̂ − x.
    pub fn e1(&self) -> DVector<f64> {
        &self.xhat - self.state()
    }

    /// The estimated tracking error e₂ = x_g − x̂.
    pub fn e2(&self) -> DVector<f64> {
        &self.goal - &self.xhat
    }

    /// The tracking error e = x_g − x.
    pub fn error(&self) -> DVector<f64> {
        &self.goal - self.state()
    }

    /// The current control input u = Ke₂.
    pub fn control(&self) -> DVector<f64> {
        &self.k * self.e2()
    }

    /// The distance ‖y − Cx_g‖ to the goal centre.
    pub fn goal_distance(&self) -> f64 {
        (&self.c * self.error()).norm()
    }

    /// Resets the estimate to the true state (a service, or the goal region's information).
    pub fn reset_estimate(&mut self) {
        self.xhat = self.state();
    }

    /// The estimated outputs ŷ^{ℓ+q}, q = 0..=n, predicted from the current estimate with
    /// e₂ ← Φe₂, Φ = e^{A_cl T_s}.
    pub fn predict_outputs(&self, n: usize) -> Vec<DVector<f64>> {
        let mut e2 = self.e2();
        let mut out = Vec::with_capacity(n + 1);
        for _ in 0..=n {
            out.push(&self.c * (&self.goal - &e2));
            e2 = &self.phi * e2;
        }
        out
    }

    /// Whether the true state and the estimate are finite.
    pub fn is_finite(&self) -> bool {
        self.state()
            .iter()
            .chain(self.xhat.iter())
            .all(|v| v.is_finite())
    }

    /// Draws this sample's disturbance and advances the plant and observer by T_s.
    pub fn step(&mut self) {
        let m = self.xhat.len();
        let half = self.dbar / 2.0;
        let d = DVector::from_iterator(m, (0..m).map(|_| self.rng.uniform(-half, half)));
        let e2 = self.e2();
        let ts = self.ts;
        let e2_next = match &mut self.plant {
            PlantState::Linear { x, step } => {
                let (xn, en) = step.apply(x, &e2, &d);
                *x = xn;
                en
            }
            PlantState::Unicycle {
                s,
                half: ph,
                substeps,
                v_min,
            } => {
                let h = ts / *substeps as f64;
                let dp = [d[0], d[1]];
                let accel = |e: &DVector<f64>| {
                    let w = &self.k * e;
                    [w[0] + d[2], w[1] + d[3]]
                };
                let mut e = e2;
                for _ in 0..*substeps {
                    let em = &*ph * &e;
                    let ee = &*ph * &em;
                    let (w0, wm, w1) = (accel(&e), accel(&em), accel(&ee));
                    let k1 = s.deriv(w0, dp, *v_min);
                    let k2 = s.add(k1, h / 2.0).deriv(wm, dp, *v_min);
                    let k3 = s.add(k2, h / 2.0).deriv(wm, dp, *v_min);
                    let k4 = s.add(k3, h).deriv(w1, dp, *v_min);
                    let inc =
                        [0, 1, 2, 3].map(|i| (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) / 6.0);
                    *s = s.add(inc, h);
                    e = ee;
                }
                e
            }
        };
        self.xhat = &self.goal - e2_next;
    }
}
