//! The conditions of Theorem 4, checked with numbers.
//!
//! Consumes: R, η, V_T, R_f, the goal, each explorer's d̄ᵢ and model (A, B, C) of an
//! [`ir::Mission`], and the Riccati solutions of [`super::riccati`]. Produces: a
//! [`TheoremTable`] — each condition held or not, and per explorer
//! ρ = 2d̄ᵢS_max(P) + 2V_T S_max(PBBᵀP) + 2S_max(PA)x̄_g, ρ* = 2d̄ᵢS_max(P) + 2S_max(PA)x̄_g and
//! Λ(ρ) = λ_max(P)ρ/(λ_min(P)k) — and one warning per condition not held. The theorem is
//! sufficient, not necessary, so nothing here is an error.

use super::linalg;
use super::params;
use super::riccati::RiccatiTable;
use crate::diag::{Diagnostic, Diagnostics, Span, codes};
use crate::ir::{self, ExplorerId};

/// Which condition of Theorem 4 a row states.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ConditionKind {
    /// V_T ∈ (0, (R − η)/S_max(C)].
    VtRange,
    /// η ∈ [0, R).
    EtaRange,
    /// Λ(ρ)·S_max(C) < R_f for one explorer.
    Consensus,
}

/// One condition, held or not, with its numbers.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Condition {
    /// Which condition.
    pub kind: ConditionKind,
    /// The explorer it is about (only for [`ConditionKind::Consensus`]).
    pub explorer: Option<ExplorerId>,
    /// The checked quantity (V_T, η or Λ(ρ)·S_max(C)).
    #[serde(serialize_with = "crate::ir::print::ser_number")]
    pub value: f64,
    /// The bound it is compared with ((R − η)/S_max(C), R or R_f).
    #[serde(serialize_with = "crate::ir::print::ser_number")]
    pub bound: f64,
    /// Whether the condition holds.
    pub holds: bool,
    /// The condition with its numbers, e.g. `0 < V_T = 1.0000 <= (R - eta)/S_max(C) = 1.0000`.
    pub statement: String,
}

/// The ultimate bounds of one explorer (Theorem 3 and Remarks 1–2).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ExplorerBounds {
    /// The explorer.
    pub explorer: ExplorerId,
    /// Its declared name.
    pub name: String,
    /// S_max(C) of its model.
    pub s_max_c: f64,
    /// S_max(P).
    pub s_max_p: f64,
    /// S_max(PBBᵀP).
    pub s_max_pbbp: f64,
    /// S_max(PA).
    pub s_max_pa: f64,
    /// ρ.
    #[serde(serialize_with = "crate::ir::print::ser_number")]
    pub rho: f64,
    /// ρ*.
    #[serde(serialize_with = "crate::ir::print::ser_number")]
    pub rho_star: f64,
    /// Λ(ρ), the bound on lim sup ‖eᵢ‖ while serviced.
    #[serde(serialize_with = "crate::ir::print::ser_number")]
    pub lambda_rho: f64,
    /// Λ(ρ*), the bound on lim sup ‖eᵢ‖ inside the goal region.
    #[serde(serialize_with = "crate::ir::print::ser_number")]
    pub lambda_rho_star: f64,
}

/// Theorem 4's conditions and the numbers behind them.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TheoremTable {
    /// Communication radius R.
    pub r: f64,
    /// Service distance η.
    pub eta: f64,
    /// V_T.
    pub v_t: f64,
    /// Goal radius R_f.
    pub r_f: f64,
    /// max over the explorers' models of S_max(C) (used for the V_T condition).
    pub s_max_c: f64,
    /// The conditions, V_T and η first, then one per explorer.
    pub conditions: Vec<Condition>,
    /// Per explorer, indexed like [`ir::Mission::explorers`].
    pub explorers: Vec<ExplorerBounds>,
}

impl TheoremTable {
    /// Whether every condition holds.
    pub fn all_hold(&self) -> bool {
        self.conditions.iter().all(|c| c.holds)
    }
}

/// Λ(ρ) = λ_max(P)ρ/(λ_min(P)k).
pub fn ultimate_bound(lambda_max: f64, lambda_min: f64, k: f64, rho: f64) -> f64 {
    lambda_max * rho / (lambda_min * k)
}

/// Checks Theorem 4 and returns its table with one warning per condition not held.
pub fn theorem4(
    mission: &ir::Mission,
    riccati: &RiccatiTable,
) -> Result<(TheoremTable, Diagnostics), Diagnostics> {
    let needed = "theorem 4";
    let p = &mission.params;
    let results = [
        params::positive(p.comm_radius.as_ref(), "R", needed, false),
        params::finite(p.eta.as_ref(), "eta", needed),
        params::finite(p.v_t.as_ref(), "VT", needed),
        params::positive(p.goal_radius.as_ref(), "Rf", needed, false),
    ];
    let mut errors = Diagnostics::new();
    let mut values = Vec::new();
    for r in results {
        match r {
            Ok(v) => values.push(v),
            Err(d) => errors.push(d),
        }
    }
    let x_g_bar = match &mission.goal {
        Some(g) if g.value.iter().all(|v| v.is_finite()) => g.value.norm(),
        _ => {
            errors.push(
                Diagnostic::error(
                    codes::E0304_BAD_PARAM,
                    "theorem 4 needs a goal state with finite entries",
                )
                .with_help("declare the explorers' goal state x_g"),
            );
            0.0
        }
    };
    let [r, eta, v_t, r_f] = values[..] else {
        return Err(errors);
    };
    if !errors.is_empty() {
        return Err(errors);
    }
    let k = riccati.k;
    let mut explorers = Vec::new();
    for (i, e) in mission.explorers.iter().enumerate() {
        let model = mission.models.get(e.model.index());
        let row = riccati.get(e.model);
        let (Some(model), Some(row)) = (model, row) else {
            errors.push(
                Diagnostic::error(
                    codes::E0000_BUG,
                    format!(
                        "explorer `{}` has no Riccati solution; this is a bug in mtlc",
                        e.name.value
                    ),
                )
                .with_label(e.span, "this explorer"),
            );
            continue;
        };
        let sol = &row.solution;
        let pbbp = &sol.p * &model.b * model.b.transpose() * &sol.p;
        let pa = &sol.p * &model.a;
        let numbers = (
            linalg::s_max(&model.c),
            linalg::s_max(&sol.p),
            linalg::s_max(&pbbp),
            linalg::s_max(&pa),
        );
        let (Some(s_max_c), Some(s_max_p), Some(s_max_pbbp), Some(s_max_pa)) = numbers else {
            errors.push(
                Diagnostic::error(
                    codes::E0300_BAD_MODEL,
                    format!(
                        "singular values for model `{}` cannot be computed",
                        model.name.value
                    ),
                )
                .with_label(model.span, "this model"),
            );
            continue;
        };
        let d_bar = e.dbar.value;
        let rho_star = 2.0 * d_bar * s_max_p + 2.0 * s_max_pa * x_g_bar;
        let rho = rho_star + 2.0 * v_t * s_max_pbbp;
        let (lmax, lmin) = (sol.lambda_max(), sol.lambda_min());
        explorers.push(ExplorerBounds {
            explorer: ExplorerId::from_index(i),
            name: e.name.value.clone(),
            s_max_c,
            s_max_p,
            s_max_pbbp,
            s_max_pa,
            rho,
            rho_star,
            lambda_rho: ultimate_bound(lmax, lmin, k, rho),
            lambda_rho_star: ultimate_bound(lmax, lmin, k, rho_star),
        });
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    let s_max_c = explorers.iter().map(|b| b.s_max_c).fold(0.0, f64::max);
    let vt_bound = if s_max_c > 0.0 {
        (r - eta) / s_max_c
    } else if r >= eta {
        f64::INFINITY
    } else {
        f64::NEG_INFINITY
    };
    let n = linalg::fmt_num;
    let mut conditions = vec![
        Condition {
            kind: ConditionKind::VtRange,
            explorer: None,
            value: v_t,
            bound: vt_bound,
            holds: v_t > 0.0 && v_t <= vt_bound,
            statement: format!(
                "0 < V_T = {} <= (R - eta)/S_max(C) = ({} - {})/{} = {}",
                n(v_t),
                n(r),
                n(eta),
                n(s_max_c),
                n(vt_bound)
            ),
        },
        Condition {
            kind: ConditionKind::EtaRange,
            explorer: None,
            value: eta,
            bound: r,
            holds: (0.0..r).contains(&eta),
            statement: format!("0 <= eta = {} < R = {}", n(eta), n(r)),
        },
    ];
    for b in &explorers {
        let value = b.lambda_rho * b.s_max_c;
        conditions.push(Condition {
            kind: ConditionKind::Consensus,
            explorer: Some(b.explorer),
            value,
            bound: r_f,
            holds: value < r_f,
            statement: format!(
                "Lambda(rho)·S_max(C) = {}·{} = {} < R_f = {}",
                n(b.lambda_rho),
                n(b.s_max_c),
                n(value),
                n(r_f)
            ),
        });
    }
    let table = TheoremTable {
        r,
        eta,
        v_t,
        r_f,
        s_max_c,
        conditions,
        explorers,
    };
    let warnings = warnings(mission, &table);
    Ok((table, warnings))
}

/// One warning per condition of the table that does not hold.
fn warnings(mission: &ir::Mission, table: &TheoremTable) -> Diagnostics {
    let span_of = |s: Option<&ir::Spanned<f64>>| s.map(|s| s.span);
    let p = &mission.params;
    let mut out = Diagnostics::new();
    for c in table.conditions.iter().filter(|c| !c.holds) {
        let (code, message, span, help): (_, String, Option<Span>, String) = match c.kind {
            ConditionKind::VtRange => (
                codes::W0310_VT_RANGE,
                "theorem 4 does not apply: `VT` is not in (0, (R - eta)/S_max(C)]".into(),
                span_of(p.v_t.as_ref()),
                format!(
                    "{}; with a larger V_T an explorer may be outside the communication radius \
                     when the relay reaches its estimate: lower `VT` or `eta`, or raise `R`",
                    c.statement
                ),
            ),
            ConditionKind::EtaRange => (
                codes::W0311_ETA_RANGE,
                "theorem 4 does not apply: `eta` is not in [0, R)".into(),
                span_of(p.eta.as_ref()),
                format!("{}; choose `eta` below `R`", c.statement),
            ),
            ConditionKind::Consensus => {
                let e = c.explorer.and_then(|e| mission.explorers.get(e.index()));
                let name = e.map(|e| e.name.value.as_str()).unwrap_or("?");
                (
                    codes::W0312_CONSENSUS,
                    format!(
                        "theorem 4 does not guarantee that explorer `{name}` reaches the goal region"
                    ),
                    e.map(|e| e.span),
                    format!(
                        "{} does not hold; the ultimate bound of the tracking error does not fit \
                         in the goal region: raise `Rf` or `k`, or lower `VT` or the \
                         disturbance bound",
                        c.statement
                    ),
                )
            }
        };
        let mut d = Diagnostic::warning(code, message).with_help(help);
        if let Some(span) = span {
            let text = match c.kind {
                ConditionKind::Consensus => "this explorer",
                ConditionKind::VtRange | ConditionKind::EtaRange => "this value",
            };
            d = d.with_label(span, text);
        }
        out.push(d);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::riccati::riccati;
    use crate::analysis::testing::paper_mission;

    #[test]
    fn paper_numbers_fail_the_consensus_condition_only() {
        let m = paper_mission();
        let ric = riccati(&m).unwrap();
        let (t, w) = theorem4(&m, &ric).unwrap();
        assert!((t.s_max_c - 1.0).abs() < 1e-12);
        let held: Vec<bool> = t.conditions.iter().map(|c| c.holds).collect();
        assert_eq!(held, vec![true, true, false, false, false]);
        // Λ(ρ) of explorer 1 is about 40 (> R_f = 5).
        let l = t.explorers[0].lambda_rho;
        assert!(l > 39.0 && l < 42.0, "Λ(ρ) = {l}");
        assert!(t.explorers.iter().all(|b| b.lambda_rho_star < b.lambda_rho));
        assert_eq!(w.len(), 3);
        assert!(
            w.iter()
                .all(|d| d.code == codes::W0312_CONSENSUS && !d.is_error())
        );
    }

    #[test]
    fn rho_matches_the_closed_form_for_the_paper() {
        let m = paper_mission();
        let ric = riccati(&m).unwrap();
        let (t, _) = theorem4(&m, &ric).unwrap();
        let k: f64 = 0.1;
        let p2 = (k / 2.0).sqrt();
        let p3 = ((2.0 * p2 + k) / 2.0).sqrt();
        let p1 = 2.0 * p2 * p3;
        let tr = p1 + p3;
        let disc = ((p1 - p3).powi(2) + 4.0 * p2 * p2).sqrt();
        let (lmax, lmin) = ((tr + disc) / 2.0, (tr - disc) / 2.0);
        let rho = 2.0 * 0.04 * lmax + 2.0 * (p2 * p2 + p3 * p3);
        let b = &t.explorers[0];
        assert!((b.rho - rho).abs() < 1e-10);
        assert!((b.lambda_rho - lmax * rho / (lmin * k)).abs() < 1e-8);
    }

    #[test]
    fn negative_eta_is_a_warning_not_an_error() {
        let mut m = paper_mission();
        m.params.eta = Some(ir::Spanned::new(-1.0, Span::new(3, 4)));
        let ric = riccati(&m).unwrap();
        let (t, w) = theorem4(&m, &ric).unwrap();
        assert!(!t.conditions[1].holds);
        assert!(
            w.iter()
                .any(|d| d.code == codes::W0311_ETA_RANGE && !d.is_error())
        );
    }

    #[test]
    fn out_of_range_eta_and_v_t_warn() {
        let mut m = paper_mission();
        m.params.eta = Some(ir::Spanned::new(6.0, Span::new(3, 4)));
        let ric = riccati(&m).unwrap();
        let (t, w) = theorem4(&m, &ric).unwrap();
        assert!(!t.conditions[0].holds && !t.conditions[1].holds);
        let codes_seen: Vec<_> = w.iter().map(|d| d.code).collect();
        assert!(codes_seen.contains(&codes::W0310_VT_RANGE));
        assert!(codes_seen.contains(&codes::W0311_ETA_RANGE));
        let eta_warning = w.iter().find(|d| d.code == codes::W0311_ETA_RANGE).unwrap();
        assert_eq!(eta_warning.labels[0].span, Span::new(3, 4));
    }
}
