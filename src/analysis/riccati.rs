//! The explorers' Riccati solution (equation (ARE) of the paper).
//!
//! Consumes: every explorer model (A, B) and the gain `k` of an [`ir::Mission`]. Produces: a
//! [`RiccatiTable`] with, per model, the symmetric positive definite P solving
//! AᵀP + PA − 2PBBᵀP + kI = 0 (a CARE with Q = kI and R = ½I), the feedback K = BᵀP of the
//! controller uᵢ = Bᵀ P e₂ᵢ, the closed loop A − BBᵀP that propagates e₂ᵢ, and their
//! eigenvalues.
//!
//! Method: the PBH test rejects models that are not stabilisable; the stable invariant subspace
//! of the Hamiltonian H = [[A, −2BBᵀ], [−kI, −Aᵀ]] is found with the matrix sign function
//! (Newton iteration with determinant scaling), P solves [W₁₂; W₂₂ + I] P = −[W₁₁ + I; W₂₁]
//! in the least-squares sense, and Newton–Kleinman steps (Lyapunov equations solved through
//! Kronecker products) refine it while the residual decreases.

use nalgebra::{Complex, DMatrix, SVD};

use super::linalg;
use super::params;
use crate::diag::{Diagnostic, Diagnostics, codes};
use crate::ir::{self, LinearModel, ModelId};

/// Cap on the sign-function iterations (convergence is quadratic once scaled).
const SIGN_MAX_ITER: usize = 100;
/// Cap on the Newton–Kleinman refinement steps.
const NEWTON_MAX_STEPS: usize = 8;

/// Why the Riccati equation of one model has no usable solution.
#[derive(Clone, Debug, PartialEq)]
pub enum CareError {
    /// An entry of A or B, or k, is not finite, or the shapes disagree.
    BadInput,
    /// (A, B) has an uncontrollable mode with non-negative real part.
    NotStabilisable {
        /// The offending eigenvalue of A.
        eigenvalue: Complex<f64>,
    },
    /// The iteration did not converge or produced no stabilising positive definite P.
    Failed {
        /// What went wrong, in words.
        reason: String,
    },
}

/// The solution of AᵀP + PA − 2PBBᵀP + kI = 0 for one model.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CareSolution {
    /// The symmetric positive definite solution P.
    #[serde(serialize_with = "linalg::ser_rows")]
    pub p: DMatrix<f64>,
    /// ‖AᵀP + PA − 2PBBᵀP + kI‖_F.
    pub residual: f64,
    /// Eigenvalues of P, ascending (all > 0).
    pub p_eigenvalues: Vec<f64>,
    /// The explorer feedback K = BᵀP (uᵢ = K e₂ᵢ).
    #[serde(serialize_with = "linalg::ser_rows")]
    pub gain: DMatrix<f64>,
    /// The closed loop A − BBᵀP (ė₂ᵢ = (A − BBᵀP) e₂ᵢ between services).
    #[serde(serialize_with = "linalg::ser_rows")]
    pub closed_loop: DMatrix<f64>,
    /// Eigenvalues of the closed loop (all with negative real part).
    #[serde(serialize_with = "linalg::ser_complex")]
    pub closed_loop_eigenvalues: Vec<Complex<f64>>,
    /// Sign-function iterations used.
    pub sign_iterations: usize,
    /// Newton–Kleinman steps accepted.
    pub newton_steps: usize,
}

impl CareSolution {
    /// λ_min(P).
    pub fn lambda_min(&self) -> f64 {
        self.p_eigenvalues.first().copied().unwrap_or(0.0)
    }

    /// λ_max(P).
    pub fn lambda_max(&self) -> f64 {
        self.p_eigenvalues.last().copied().unwrap_or(0.0)
    }
}

/// The Riccati solution of one explorer model.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RiccatiRow {
    /// The model.
    pub model: ModelId,
    /// Its declared name.
    pub name: String,
    /// The solution.
    #[serde(flatten)]
    pub solution: CareSolution,
}

/// One row per explorer model, indexed like [`ir::Mission::models`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RiccatiTable {
    /// The gain k of the equation.
    pub k: f64,
    /// The rows.
    pub rows: Vec<RiccatiRow>,
}

impl RiccatiTable {
    /// The row of model `id`.
    pub fn get(&self, id: ModelId) -> Option<&RiccatiRow> {
        self.rows.iter().find(|r| r.model == id)
    }
}

/// ‖AᵀP + PA − 2PBBᵀP + kI‖_F.
pub fn care_residual(a: &DMatrix<f64>, b: &DMatrix<f64>, k: f64, p: &DMatrix<f64>) -> f64 {
    let n = a.nrows();
    let g = b * b.transpose() * 2.0;
    let r = a.transpose() * p + p * a - p * &g * p + DMatrix::identity(n, n) * k;
    r.norm()
}

/// An eigenvalue of A with Re λ ≥ 0 for which rank[A − λI, B] < n, if any (PBH test).
pub fn uncontrollable_unstable_mode(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
) -> Result<Option<Complex<f64>>, CareError> {
    let n = a.nrows();
    let eig = linalg::eigenvalues(a).ok_or(CareError::BadInput)?;
    let scale = 1.0 + linalg::s_max(a).unwrap_or(0.0) + linalg::s_max(b).unwrap_or(0.0);
    for lambda in eig {
        if lambda.re < -1e-8 * scale {
            continue;
        }
        let mut m = DMatrix::<Complex<f64>>::zeros(n, n + b.ncols());
        for i in 0..n {
            for j in 0..n {
                m[(i, j)] = Complex::new(a[(i, j)], 0.0);
            }
            m[(i, i)] -= lambda;
            for j in 0..b.ncols() {
                m[(i, n + j)] = Complex::new(b[(i, j)], 0.0);
            }
        }
        let svd = SVD::try_new(m, false, false, f64::EPSILON, 10_000).ok_or(CareError::BadInput)?;
        let rank = svd
            .singular_values
            .iter()
            .filter(|s| **s > 1e-9 * scale)
            .count();
        if rank < n {
            return Ok(Some(lambda));
        }
    }
    Ok(None)
}

/// Solves AᵀP + PA − 2PBBᵀP + kI = 0 for the stabilising P (see the module docs).
pub fn solve_care(a: &DMatrix<f64>, b: &DMatrix<f64>, k: f64) -> Result<CareSolution, CareError> {
    let n = a.nrows();
    let shapes_ok = a.is_square() && b.nrows() == n;
    if !shapes_ok || !linalg::all_finite(a) || !linalg::all_finite(b) || !k.is_finite() || k <= 0.0
    {
        return Err(CareError::BadInput);
    }
    if let Some(eigenvalue) = uncontrollable_unstable_mode(a, b)? {
        return Err(CareError::NotStabilisable { eigenvalue });
    }
    let g = b * b.transpose() * 2.0;
    let (p0, sign_iterations) = sign_function_solution(a, &g, k)?;
    let mut p = linalg::symmetrise(&p0);
    let mut residual = care_residual(a, b, k, &p);
    let mut newton_steps = 0;
    for _ in 0..NEWTON_MAX_STEPS {
        let Some(next) = newton_kleinman_step(a, &g, k, &p) else {
            break;
        };
        let r = care_residual(a, b, k, &next);
        if r.is_nan() || r >= residual {
            break;
        }
        p = next;
        residual = r;
        newton_steps += 1;
    }
    let fail = |reason: &str| CareError::Failed {
        reason: reason.to_string(),
    };
    let p_eigenvalues = linalg::sym_eigenvalues(&p).ok_or_else(|| fail("eigenvalues of P"))?;
    if p_eigenvalues.first().is_some_and(|l| *l <= 0.0) {
        return Err(fail("P is not positive definite"));
    }
    let closed_loop = a - b * b.transpose() * &p;
    let closed_loop_eigenvalues =
        linalg::eigenvalues(&closed_loop).ok_or_else(|| fail("closed-loop eigenvalues"))?;
    if closed_loop_eigenvalues.iter().any(|l| l.re >= 0.0) {
        return Err(fail("the closed loop A - BBᵀP is not stable"));
    }
    let scale = 1.0 + k * (n as f64).sqrt() + p.norm() * (a.norm() + g.norm() * p.norm());
    if residual.is_nan() || residual > 1e-8 * scale {
        return Err(fail("the residual did not become small"));
    }
    Ok(CareSolution {
        gain: b.transpose() * &p,
        p,
        residual,
        p_eigenvalues,
        closed_loop,
        closed_loop_eigenvalues,
        sign_iterations,
        newton_steps,
    })
}

/// P from the sign of the Hamiltonian, and the number of iterations used.
fn sign_function_solution(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    k: f64,
) -> Result<(DMatrix<f64>, usize), CareError> {
    let n = a.nrows();
    let fail = |reason: &str| CareError::Failed {
        reason: reason.to_string(),
    };
    if n == 0 {
        return Ok((DMatrix::zeros(0, 0), 0));
    }
    let mut z = DMatrix::<f64>::zeros(2 * n, 2 * n);
    z.view_mut((0, 0), (n, n)).copy_from(a);
    z.view_mut((0, n), (n, n)).copy_from(&(-g));
    z.view_mut((n, 0), (n, n))
        .copy_from(&(DMatrix::<f64>::identity(n, n) * -k));
    z.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    let mut iterations = 0;
    let mut converged = false;
    let mut scaling = true;
    while iterations < SIGN_MAX_ITER {
        iterations += 1;
        let lu = z.clone().lu();
        let u = lu.u();
        let log_det: f64 = u.diagonal().iter().map(|d| d.abs().ln()).sum();
        let inv = lu
            .try_inverse()
            .ok_or_else(|| fail("the Hamiltonian has an eigenvalue on the imaginary axis"))?;
        let c = if scaling {
            (log_det / (2 * n) as f64).exp()
        } else {
            1.0
        };
        if !c.is_finite() || c <= 0.0 {
            return Err(fail("the sign iteration broke down"));
        }
        let next = (&z / c + inv * c) * 0.5;
        if !linalg::all_finite(&next) {
            return Err(fail("the sign iteration diverged"));
        }
        let change = (&next - &z).norm() / next.norm().max(f64::MIN_POSITIVE);
        z = next;
        if change < 1e-2 {
            scaling = false;
        }
        if change < 1e-13 {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(fail("the sign iteration did not converge"));
    }
    let w11 = z.view((0, 0), (n, n));
    let w12 = z.view((0, n), (n, n));
    let w21 = z.view((n, 0), (n, n));
    let w22 = z.view((n, n), (n, n));
    let mut lhs = DMatrix::<f64>::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n)).copy_from(&w12);
    lhs.view_mut((n, 0), (n, n))
        .copy_from(&(w22 + DMatrix::<f64>::identity(n, n)));
    let mut rhs = DMatrix::<f64>::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n))
        .copy_from(&(-(w11 + DMatrix::<f64>::identity(n, n))));
    rhs.view_mut((n, 0), (n, n)).copy_from(&(-w21));
    let svd = SVD::try_new(lhs, true, true, f64::EPSILON, 10_000)
        .ok_or_else(|| fail("the least-squares solve did not converge"))?;
    let p = svd
        .solve(&rhs, 1e-14)
        .map_err(|_| fail("the least-squares solve failed"))?;
    if !linalg::all_finite(&p) {
        return Err(fail("the least-squares solve produced non-finite entries"));
    }
    Ok((p, iterations))
}

/// One Newton–Kleinman step: solves (A − GP)ᵀX + X(A − GP) = −(kI + PGP) for X.
fn newton_kleinman_step(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    k: f64,
    p: &DMatrix<f64>,
) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    let ak = a - g * p;
    let rhs = -(DMatrix::<f64>::identity(n, n) * k + p * g * p);
    let x = solve_lyapunov(&ak, &rhs)?;
    Some(linalg::symmetrise(&x))
}

/// Solves AᵀX + XA = C through (I ⊗ Aᵀ + Aᵀ ⊗ I) vec X = vec C.
pub fn solve_lyapunov(a: &DMatrix<f64>, c: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    let at = a.transpose();
    let eye = DMatrix::<f64>::identity(n, n);
    let l = eye.kronecker(&at) + at.kronecker(&eye);
    let v = nalgebra::DVector::from_column_slice(c.as_slice());
    let x = l.lu().solve(&v)?;
    linalg::all_finite(&DMatrix::from_column_slice(n * n, 1, x.as_slice()))
        .then(|| DMatrix::from_column_slice(n, n, x.as_slice()))
}

/// The Riccati pass: one row per explorer model of the mission.
pub fn riccati(mission: &ir::Mission) -> Result<RiccatiTable, Diagnostics> {
    let k = params::positive(
        mission.params.k.as_ref(),
        "k",
        "the explorers' Riccati equation",
        false,
    )
    .map_err(|d| {
        Diagnostics::from(Diagnostic {
            code: codes::E0301_BAD_GAIN,
            ..d
        })
    })?;
    let mut errors = Diagnostics::new();
    let mut rows = Vec::new();
    for (i, model) in mission.models.iter().enumerate() {
        match solve_care(&model.a, &model.b, k) {
            Ok(solution) => rows.push(RiccatiRow {
                model: ModelId::from_index(i),
                name: model.name.value.clone(),
                solution,
            }),
            Err(e) => errors.push(care_diagnostic(model, k, e)),
        }
    }
    if errors.is_empty() {
        Ok(RiccatiTable { k, rows })
    } else {
        Err(errors)
    }
}

/// The diagnostic of a failed Riccati solve, labelled on the model.
fn care_diagnostic(model: &LinearModel, k: f64, e: CareError) -> Diagnostic {
    let name = &model.name.value;
    match e {
        CareError::BadInput => Diagnostic::error(
            codes::E0300_BAD_MODEL,
            format!("model `{name}` has non-finite or mis-shaped matrices"),
        )
        .with_label(model.span, "in this model")
        .with_help("every entry of `A` and `B` must be a finite number"),
        CareError::NotStabilisable { eigenvalue } => Diagnostic::error(
            codes::E0302_NOT_STABILISABLE,
            format!("model `{name}` is not stabilisable"),
        )
        .with_label(
            model.span,
            format!(
                "the mode at λ = {} is neither stable nor reachable through `B`",
                linalg::fmt_complex(eigenvalue)
            ),
        )
        .with_help(
            "the explorer controller u = BᵀP e₂ needs (A, B) stabilisable: \
             give `B` an input acting on that mode or make the mode stable in `A`",
        ),
        CareError::Failed { reason } => Diagnostic::error(
            codes::E0303_RICCATI_FAILED,
            format!("the riccati equation of model `{name}` could not be solved"),
        )
        .with_label(model.span, reason)
        .with_help(format!(
            "check the scaling of `A` and `B`; k = {} may be too small or too large for this model",
            linalg::fmt_num(k)
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper_ab() -> (DMatrix<f64>, DMatrix<f64>) {
        let a = DMatrix::from_row_slice(
            4,
            4,
            &[
                0.0, 0.0, 1.0, 0.0, //
                0.0, 0.0, 0.0, 1.0, //
                0.0, 0.0, 0.0, 0.0, //
                0.0, 0.0, 0.0, 0.0,
            ],
        );
        let b = DMatrix::from_row_slice(4, 2, &[0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0]);
        (a, b)
    }

    fn round2(v: f64) -> f64 {
        (v * 100.0).round() / 100.0
    }

    #[test]
    fn paper_explorer_p_rounds_to_the_papers_matrix() {
        let (a, b) = paper_ab();
        let s = solve_care(&a, &b, 0.1).unwrap();
        assert!(s.residual < 1e-9, "residual {}", s.residual);
        let expected = [
            [0.23, 0.0, 0.22, 0.0],
            [0.0, 0.23, 0.0, 0.22],
            [0.22, 0.0, 0.52, 0.0],
            [0.0, 0.22, 0.0, 0.52],
        ];
        for (i, row) in expected.iter().enumerate() {
            for (j, want) in row.iter().enumerate() {
                assert_eq!(round2(s.p[(i, j)]), *want, "P[{i},{j}] = {}", s.p[(i, j)]);
            }
        }
    }

    #[test]
    fn paper_explorer_matches_the_closed_form() {
        // Per axis: p₂ = √(k/2), p₃ = √((2p₂ + k)/2), p₁ = 2p₂p₃.
        let k: f64 = 0.1;
        let p2 = (k / 2.0).sqrt();
        let p3 = ((2.0 * p2 + k) / 2.0).sqrt();
        let p1 = 2.0 * p2 * p3;
        let (a, b) = paper_ab();
        let s = solve_care(&a, &b, k).unwrap();
        for (i, j, want) in [(0, 0, p1), (0, 2, p2), (2, 2, p3), (1, 3, p2), (0, 1, 0.0)] {
            assert!((s.p[(i, j)] - want).abs() < 1e-10, "P[{i},{j}]");
        }
        assert!((&s.p - s.p.transpose()).norm() < 1e-14);
        assert!(s.lambda_min() > 0.0);
        assert!(s.closed_loop_eigenvalues.iter().all(|l| l.re < 0.0));
        assert_eq!(s.gain.shape(), (2, 4));
        assert!((s.gain[(0, 2)] - p3).abs() < 1e-10);
    }

    #[test]
    fn unstable_coupled_system_is_solved_to_small_residual() {
        let a = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 0.0, -1.0, 0.5, 3.0, 0.0, 0.0, 2.0]);
        let b = DMatrix::from_row_slice(3, 1, &[0.0, 0.0, 1.0]);
        let s = solve_care(&a, &b, 2.0).unwrap();
        assert!(s.residual < 1e-9, "residual {}", s.residual);
        assert!(s.closed_loop_eigenvalues.iter().all(|l| l.re < 0.0));
    }

    #[test]
    fn uncontrollable_integrator_is_not_stabilisable() {
        // The second axis has no input: its double integrator cannot be stabilised.
        let (a, _) = paper_ab();
        let b = DMatrix::from_row_slice(4, 1, &[0.0, 0.0, 1.0, 0.0]);
        match solve_care(&a, &b, 0.1) {
            Err(CareError::NotStabilisable { eigenvalue }) => assert!(eigenvalue.norm() < 1e-9),
            other => panic!("expected NotStabilisable, got {other:?}"),
        }
    }

    #[test]
    fn defective_uncontrollable_mode_is_found_in_rotated_coordinates() {
        // A Jordan block (λ = 0.5, size 3) that B cannot reach, hidden by a change of basis:
        // its computed eigenvalues are perturbed, the PBH test must still see the rank drop.
        let j = DMatrix::from_row_slice(
            4,
            4,
            &[
                0.5, 1.0, 0.0, 0.0, 0.0, 0.5, 1.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0, -1.0,
            ],
        );
        let t = DMatrix::from_row_slice(
            4,
            4,
            &[
                1.0, 2.0, 0.3, -1.0, 0.5, 1.0, 2.0, 0.1, -0.7, 0.2, 1.0, 0.4, 0.3, -0.2, 0.6, 1.0,
            ],
        );
        let ti = t.clone().try_inverse().unwrap();
        let a = &t * j * &ti;
        let hidden = &t * DMatrix::from_row_slice(4, 1, &[0.0, 0.0, 0.0, 1.0]);
        assert!(matches!(
            solve_care(&a, &hidden, 1.0),
            Err(CareError::NotStabilisable { eigenvalue }) if (eigenvalue.re - 0.5).abs() < 1e-3
        ));
        let reaching = &t * DMatrix::from_row_slice(4, 1, &[0.0, 0.0, 1.0, 1.0]);
        assert!(solve_care(&a, &reaching, 1.0).unwrap().residual < 1e-9);
    }

    #[test]
    fn stable_uncontrolled_mode_is_stabilisable() {
        let a = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, 1.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let s = solve_care(&a, &b, 1.0).unwrap();
        assert!(s.residual < 1e-9);
        // The uncontrolled stable mode solves a Lyapunov equation: −2p₁₁ + 1 = 0.
        assert!((s.p[(0, 0)] - 0.5).abs() < 1e-10);
    }

    #[test]
    fn bad_gain_and_non_finite_entries_are_rejected() {
        let (a, b) = paper_ab();
        assert_eq!(solve_care(&a, &b, 0.0), Err(CareError::BadInput));
        let mut bad = a.clone();
        bad[(0, 0)] = f64::INFINITY;
        assert_eq!(solve_care(&bad, &b, 0.1), Err(CareError::BadInput));
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]

        #[test]
        fn random_full_input_systems_are_solved(
            n in 1usize..5,
            entries in proptest::collection::vec(-3.0f64..3.0, 16),
            k in 0.01f64..10.0,
        ) {
            // B = I makes every (A, B) controllable; the solution must satisfy the equation.
            let a = DMatrix::from_fn(n, n, |i, j| entries[i * 4 + j]);
            let b = DMatrix::<f64>::identity(n, n);
            let s = solve_care(&a, &b, k).unwrap();
            let scale = 1.0 + s.p.norm() * (a.norm() + s.p.norm());
            proptest::prop_assert!(s.residual < 1e-9 * scale, "residual {}", s.residual);
            proptest::prop_assert!(s.lambda_min() > 0.0);
            proptest::prop_assert!(s.closed_loop_eigenvalues.iter().all(|l| l.re < 0.0));
        }
    }

    #[test]
    fn lyapunov_solution_satisfies_the_equation() {
        let a = DMatrix::from_row_slice(2, 2, &[-1.0, 2.0, 0.0, -3.0]);
        let c = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, -1.0]);
        let x = solve_lyapunov(&a, &c).unwrap();
        assert!((a.transpose() * &x + &x * &a - c).norm() < 1e-12);
    }
}
