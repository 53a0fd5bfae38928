//! Maximum dwell-time bounds (Theorem 1) and their sampled form nᵢ (Section IV).
//!
//! Consumes: each explorer's model A and disturbance bound d̄ᵢ, the goal x_g, V_T and T_s of an
//! [`ir::Mission`]. Produces: a [`DwellTable`] with, per explorer, S_max(A), x̄_g = ‖x_g‖,
//! κᵢ = S_max(A)·x̄_g + d̄ᵢ, the maximum dwell time
//! τᵢ = ln(V_T·S_max(A)/κᵢ + 1)/S_max(A) (V_T/κᵢ when S_max(A) = 0) and
//! nᵢ = ⌊τᵢ/T_s⌋, the largest number of samples with nᵢ·T_s ≤ τᵢ.

use super::linalg;
use super::params;
use crate::diag::{Diagnostic, Diagnostics, codes};
use crate::ir::{self, ExplorerId};

/// The dwell-time bound of one explorer.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct DwellRow {
    /// The explorer.
    pub explorer: ExplorerId,
    /// Its declared name.
    pub name: String,
    /// S_max(A) of its model.
    pub s_max_a: f64,
    /// x̄_g = ‖x_g‖.
    pub x_g_bar: f64,
    /// d̄ᵢ.
    pub d_bar: f64,
    /// κᵢ = S_max(A)·x̄_g + d̄ᵢ.
    pub kappa: f64,
    /// τᵢ in seconds.
    pub tau: f64,
    /// nᵢ = ⌊τᵢ/T_s⌋ in samples (≥ 1).
    pub n: u32,
}

/// One row per explorer, indexed like [`ir::Mission::explorers`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct DwellTable {
    /// T_s in seconds.
    pub ts: f64,
    /// V_T.
    pub v_t: f64,
    /// The rows.
    pub rows: Vec<DwellRow>,
}

impl DwellTable {
    /// nᵢ of explorer `e`.
    pub fn steps(&self, e: ExplorerId) -> Option<u32> {
        self.rows.get(e.index()).map(|r| r.n)
    }
}

/// τ = ln(V_T·s/κ + 1)/s, with the limit V_T/κ at s = 0.
pub fn max_dwell_time(s_max_a: f64, kappa: f64, v_t: f64) -> f64 {
    if s_max_a == 0.0 {
        v_t / kappa
    } else {
        (v_t * s_max_a / kappa).ln_1p() / s_max_a
    }
}

/// The largest n with n·T_s ≤ τ, reading a quotient within 1e-9 (relative) of an integer as
/// that integer so that, e.g., τ = 3 and T_s = 0.1 give 30 and not 29. Saturates at `u32::MAX`.
pub fn samples_within(tau: f64, ts: f64) -> u32 {
    let q = tau / ts;
    if q.is_nan() || q <= 0.0 {
        return 0;
    }
    let r = q.round();
    let n = if (q - r).abs() <= 1e-9 * r.max(1.0) {
        r
    } else {
        q.floor()
    };
    if n >= f64::from(u32::MAX) {
        u32::MAX
    } else {
        // n is a non-negative integer below u32::MAX here.
        n as u32
    }
}

/// The dwell-time pass.
pub fn dwell(mission: &ir::Mission) -> Result<DwellTable, Diagnostics> {
    let needed = "the dwell-time bound";
    let mut errors = Diagnostics::new();
    let ts = params::positive(mission.params.ts.as_ref(), "Ts", needed, false);
    let v_t = params::positive(mission.params.v_t.as_ref(), "VT", needed, false);
    let goal = match &mission.goal {
        Some(g) if g.value.iter().all(|v| v.is_finite()) => Some(g.value.norm()),
        Some(g) => {
            errors.push(
                Diagnostic::error(codes::E0304_BAD_PARAM, "the goal has a non-finite entry")
                    .with_label(g.span, "this goal")
                    .with_help("every entry of the goal state must be a finite number"),
            );
            None
        }
        None => {
            errors.push(
                Diagnostic::error(
                    codes::E0304_BAD_PARAM,
                    "the goal state is missing but the dwell-time bound needs it",
                )
                .with_help("declare the explorers' goal state x_g"),
            );
            None
        }
    };
    let (ts, v_t) = match (ts, v_t) {
        (Ok(ts), Ok(v_t)) => (ts, v_t),
        (ts, v_t) => {
            for d in ts.err().into_iter().chain(v_t.err()) {
                errors.push(d);
            }
            return Err(errors);
        }
    };
    let Some(x_g_bar) = goal else {
        return Err(errors);
    };
    let mut rows = Vec::new();
    for (i, e) in mission.explorers.iter().enumerate() {
        let name = &e.name.value;
        let d_bar = match params::positive(
            Some(&e.dbar),
            &format!("disturbance bound of `{name}`"),
            needed,
            false,
        ) {
            Ok(d) => d,
            Err(d) => {
                errors.push(d);
                continue;
            }
        };
        let Some(model) = mission.models.get(e.model.index()) else {
            errors.push(
                Diagnostic::error(
                    codes::E0000_BUG,
                    format!("explorer `{name}` refers to a missing model; this is a bug in mtlc"),
                )
                .with_label(e.span, "this explorer"),
            );
            continue;
        };
        let Some(s_max_a) = linalg::s_max(&model.a) else {
            errors.push(
                Diagnostic::error(
                    codes::E0300_BAD_MODEL,
                    format!(
                        "the singular values of `A` of model `{}` cannot be computed",
                        model.name.value
                    ),
                )
                .with_label(model.span, "this model")
                .with_help("every entry of `A` must be a finite number"),
            );
            continue;
        };
        let kappa = s_max_a * x_g_bar + d_bar;
        let tau = max_dwell_time(s_max_a, kappa, v_t);
        let n = samples_within(tau, ts);
        if n == 0 {
            errors.push(
                Diagnostic::error(
                    codes::E0305_DWELL_TOO_SHORT,
                    format!(
                        "explorer `{name}` must be serviced at least every {} s, which is less than one sampling period",
                        linalg::fmt_num(tau)
                    ),
                )
                .with_label(e.dbar.span, format!("κ = S_max(A)·‖x_g‖ + dbar = {}", linalg::fmt_num(kappa)))
                .with_help(format!(
                    "no sampled schedule meets τ = {} s with Ts = {ts}: decrease `Ts` below τ, \
                     increase `VT`, or lower the disturbance bound of `{name}`",
                    linalg::fmt_num(tau)
                )),
            );
            continue;
        }
        rows.push(DwellRow {
            explorer: ExplorerId::from_index(i),
            name: name.clone(),
            s_max_a,
            x_g_bar,
            d_bar,
            kappa,
            tau,
            n,
        });
    }
    if errors.is_empty() {
        Ok(DwellTable { ts, v_t, rows })
    } else {
        Err(errors)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::testing::paper_mission;

    #[test]
    fn paper_dwell_bounds_are_6_7_7() {
        let table = dwell(&paper_mission()).unwrap();
        let n: Vec<u32> = table.rows.iter().map(|r| r.n).collect();
        assert_eq!(n, vec![6, 7, 7]);
        for r in &table.rows {
            assert!((r.s_max_a - 1.0).abs() < 1e-12);
            assert_eq!(r.x_g_bar, 0.0);
            assert_eq!(r.kappa, r.d_bar);
            // τ lies in [n·T_s, (n + 1)·T_s).
            assert!(f64::from(r.n) * 0.5 <= r.tau && r.tau < f64::from(r.n + 1) * 0.5);
        }
        assert!((table.rows[0].tau - 26.0_f64.ln()).abs() < 1e-12);
    }

    #[test]
    fn zero_singular_value_uses_the_limit() {
        assert_eq!(max_dwell_time(0.0, 0.5, 2.0), 4.0);
        assert!((max_dwell_time(1e-12, 0.5, 2.0) - 4.0).abs() < 1e-9);
    }

    #[test]
    fn sample_count_guards_round_off() {
        assert_eq!(samples_within(3.0, 0.1), 30);
        assert_eq!(samples_within(2.9999, 0.1), 29);
        assert_eq!(samples_within(0.49, 0.5), 0);
        assert_eq!(samples_within(1e300, 1.0), u32::MAX);
    }

    #[test]
    fn dwell_shorter_than_a_sample_is_an_error() {
        let mut m = paper_mission();
        m.params.ts = Some(ir::Spanned::new(5.0, crate::diag::Span::new(1, 2)));
        let err = dwell(&m).unwrap_err();
        assert_eq!(err.len(), 3);
        let d = err.iter().next().unwrap();
        assert_eq!(d.code, codes::E0305_DWELL_TOO_SHORT);
        assert!(d.message.contains("`e1`"));
        assert!(d.help.as_deref().unwrap_or("").contains("decrease `Ts`"));
    }

    #[test]
    fn missing_v_t_is_reported() {
        let mut m = paper_mission();
        m.params.v_t = None;
        let err = dwell(&m).unwrap_err();
        assert!(
            err.iter()
                .any(|d| d.code == codes::E0304_BAD_PARAM && d.message.contains("`VT`"))
        );
    }
}
