//! Exact zero-order-hold discretisation of the relay and explorer models.
//!
//! A relay declared with `time = discrete;` is already discrete: its (Ā, B̄) are the declared
//! (A, B), and it needs no `Ts` (nor a matrix logarithm: delays and singular A are allowed).
//!
//! Consumes: the relay model (A₀, B₀), every explorer model (A, B), the sampling period T_s and,
//! when available, the explorers' closed loops A − BBᵀP from [`super::riccati`]. Produces: a
//! [`DiscretizationTable`] with (Ā, B̄) = (e^{A T_s}, ∫₀^{T_s} e^{As} ds B) for each model, read
//! off the exponential of the augmented matrix [[A, B], [0, 0]]·T_s, and for each explorer model
//! Φ = e^{(A − BBᵀP) T_s}, the exact propagator of e₂ᵢ between samples (so that the estimate
//! at the next sample is x_g − Φ (x_g − x̂ᵢ)).

use nalgebra::DMatrix;

use super::linalg;
use super::params;
use super::riccati::RiccatiTable;
use crate::diag::{Diagnostic, Diagnostics, codes};
use crate::ir::{self, LinearModel, ModelId};

/// A discretised model.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct DiscreteModel {
    /// Declared model name.
    pub name: String,
    /// The declared time domain: for [`ir::Time::Discrete`] (Ā, B̄) are the declared (A, B).
    pub time: ir::Time,
    /// Ā = e^{A T_s}.
    #[serde(serialize_with = "linalg::ser_rows")]
    pub a_bar: DMatrix<f64>,
    /// B̄ = ∫₀^{T_s} e^{As} ds B.
    #[serde(serialize_with = "linalg::ser_rows")]
    pub b_bar: DMatrix<f64>,
    /// Φ = e^{(A − BBᵀP) T_s} (explorer models with a Riccati solution only).
    #[serde(serialize_with = "linalg::ser_opt_rows")]
    pub phi: Option<DMatrix<f64>>,
}

/// The discretised relay and explorer models.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct DiscretizationTable {
    /// The sampling period T_s in seconds (`None` only for a discrete-time relay without
    /// explorer models and without `Ts`).
    pub ts: Option<f64>,
    /// The relay, when declared.
    pub relay: Option<DiscreteModel>,
    /// The explorer models, indexed like [`ir::Mission::models`].
    pub models: Vec<DiscreteModel>,
}

impl DiscretizationTable {
    /// The discretisation of explorer model `id`.
    pub fn model(&self, id: ModelId) -> Option<&DiscreteModel> {
        self.models.get(id.index())
    }
}

/// (Ā, B̄) of ẋ = Ax + Bu held constant over `Ts`, or `None` for non-finite or mis-shaped input.
pub fn zoh(a: &DMatrix<f64>, b: &DMatrix<f64>, ts: f64) -> Option<(DMatrix<f64>, DMatrix<f64>)> {
    let n = a.nrows();
    let m = b.ncols();
    if !a.is_square() || b.nrows() != n || !ts.is_finite() {
        return None;
    }
    let mut aug = DMatrix::<f64>::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(&(a * ts));
    aug.view_mut((0, n), (n, m)).copy_from(&(b * ts));
    let e = linalg::expm(&aug)?;
    Some((
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    ))
}

/// Φ = e^{A_cl T_s}, the exact propagator of ė = A_cl e over one sample.
pub fn closed_loop_step(acl: &DMatrix<f64>, ts: f64) -> Option<DMatrix<f64>> {
    ts.is_finite().then_some(())?;
    linalg::expm(&(acl * ts))
}

/// The discretisation pass. `Ts` is needed unless the mission's only model is a discrete-time
/// relay.
pub fn discretize(
    mission: &ir::Mission,
    riccati: Option<&RiccatiTable>,
) -> Result<DiscretizationTable, Diagnostics> {
    let discrete_relay_only = mission.models.is_empty()
        && mission
            .relay
            .as_ref()
            .is_some_and(|r| r.model.time == ir::Time::Discrete);
    let ts = if discrete_relay_only && mission.params.ts.is_none() {
        None
    } else {
        Some(
            params::positive(
                mission.params.ts.as_ref(),
                "Ts",
                "the discretisation",
                false,
            )
            .map_err(Diagnostics::from)?,
        )
    };
    let mut errors = Diagnostics::new();
    let mut one = |model: &LinearModel, acl: Option<&DMatrix<f64>>| {
        let name = model.name.value.clone();
        let time = model.time;
        if time == ir::Time::Discrete {
            return Some(DiscreteModel {
                name,
                time,
                a_bar: model.a.clone(),
                b_bar: model.b.clone(),
                phi: None,
            });
        }
        let ts = ts?;
        let ab = zoh(&model.a, &model.b, ts);
        let phi = acl.map(|acl| closed_loop_step(acl, ts));
        match (ab, phi) {
            (Some((a_bar, b_bar)), None) => Some(DiscreteModel {
                name,
                time,
                a_bar,
                b_bar,
                phi: None,
            }),
            (Some((a_bar, b_bar)), Some(Some(phi))) => Some(DiscreteModel {
                name,
                time,
                a_bar,
                b_bar,
                phi: Some(phi),
            }),
            _ => {
                errors.push(
                    Diagnostic::error(
                        codes::E0300_BAD_MODEL,
                        format!("model `{name}` cannot be discretised with ts = {ts}"),
                    )
                    .with_label(model.span, "this model")
                    .with_help(
                        "the entries of `A` and `B` must be finite and e^{A ts} must not overflow",
                    ),
                );
                None
            }
        }
    };
    let relay = mission.relay.as_ref().and_then(|r| one(&r.model, None));
    let models: Vec<DiscreteModel> = mission
        .models
        .iter()
        .enumerate()
        .filter_map(|(i, model)| {
            let acl = riccati
                .and_then(|t| t.get(ModelId::from_index(i)))
                .map(|r| &r.solution.closed_loop);
            one(model, acl)
        })
        .collect();
    if errors.is_empty() {
        Ok(DiscretizationTable { ts, relay, models })
    } else {
        Err(errors)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn double_integrator_matches_the_closed_form() {
        // Ā = [[1, T], [0, 1]], B̄ = [T²/2, T].
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        for ts in [0.01, 0.5, 3.0] {
            let (ad, bd) = zoh(&a, &b, ts).unwrap();
            let want_a = DMatrix::from_row_slice(2, 2, &[1.0, ts, 0.0, 1.0]);
            let want_b = DMatrix::from_row_slice(2, 1, &[ts * ts / 2.0, ts]);
            assert!((ad - want_a).norm() < 1e-13, "Ā at ts = {ts}");
            assert!((bd - want_b).norm() < 1e-13, "B̄ at ts = {ts}");
        }
    }

    #[test]
    fn first_order_lag_matches_the_closed_form() {
        // ẋ = −a x + u: Ā = e^{−aT}, B̄ = (1 − e^{−aT})/a.
        let (alpha, ts) = (2.5_f64, 0.4_f64);
        let a = DMatrix::from_element(1, 1, -alpha);
        let b = DMatrix::from_element(1, 1, 1.0);
        let (ad, bd) = zoh(&a, &b, ts).unwrap();
        assert!((ad[(0, 0)] - (-alpha * ts).exp()).abs() < 1e-14);
        assert!((bd[(0, 0)] - (1.0 - (-alpha * ts).exp()) / alpha).abs() < 1e-14);
    }

    #[test]
    fn closed_loop_step_composes_over_two_samples() {
        let acl = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -0.2, -0.7]);
        let one = closed_loop_step(&acl, 0.5).unwrap();
        let two = closed_loop_step(&acl, 1.0).unwrap();
        assert!((&one * &one - two).norm() < 1e-13);
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]

        #[test]
        fn two_half_steps_make_one_step(
            n in 1usize..5,
            m in 1usize..3,
            entries in proptest::collection::vec(-2.0f64..2.0, 24),
            ts in 0.01f64..2.0,
        ) {
            // Holding u over 2T equals holding it over T twice: (Ā², ĀB̄ + B̄).
            let a = DMatrix::from_fn(n, n, |i, j| entries[i * 4 + j]);
            let b = DMatrix::from_fn(n, m, |i, j| entries[16 + i * 2 + j]);
            let (a1, b1) = zoh(&a, &b, ts).unwrap();
            let (a2, b2) = zoh(&a, &b, 2.0 * ts).unwrap();
            let scale = 1.0 + a2.norm() + b2.norm();
            proptest::prop_assert!((&a1 * &a1 - &a2).norm() < 1e-11 * scale);
            proptest::prop_assert!((&a1 * &b1 + &b1 - &b2).norm() < 1e-11 * scale);
        }
    }

    #[test]
    fn mis_shaped_input_gives_none() {
        let a = DMatrix::from_element(2, 2, 0.0);
        let b = DMatrix::from_element(3, 1, 0.0);
        assert!(zoh(&a, &b, 0.5).is_none());
    }
}
