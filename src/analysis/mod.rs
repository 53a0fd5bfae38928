//! Theory passes over the lowered mission (Sections II–V of the paper).
//!
//! Consumes: an [`ir::Mission`]. Produces: [`Analysed`] — the mission with `service` expanded and
//! a [`Report`] of tables (necessary lengths, discretisations, Riccati solution, dwell-time
//! bounds, Theorem 4's conditions) — or the errors that make the theory inapplicable.
//!
//! Each pass is a pure function returning a table: [`horizon::horizons`],
//! [`riccati::riccati`], [`discretize::discretize`], [`dwell::dwell`], [`theorem::theorem4`]
//! and [`service::expand_service`] (the only one that changes the mission). [`analyse`] runs
//! them in that order; a pass whose parameters are missing is skipped with a note in the
//! report, except that a mission using `service` must have everything the dwell-time bounds
//! need. `docs/theory.md` states the formulas, conventions and the JSON form of the report.

pub mod discretize;
pub mod dwell;
pub mod horizon;
mod linalg;
mod params;
mod render;
pub mod riccati;
pub mod service;
#[cfg(test)]
mod testing;
pub mod theorem;

use nalgebra::{DMatrix, DVector};

use crate::diag::{Diagnostic, Diagnostics, codes};
use crate::ir::{self, ExplorerId, LinearModel, ModelId};

/// A mission after the theory passes.
#[derive(Clone, Debug)]
pub struct Analysed {
    /// The mission, `service` nodes expanded with the dwell-time bounds.
    pub mission: ir::Mission,
    /// The tables `mtlc check` prints.
    pub report: Report,
    /// Warnings (conditions of the theory not held, suspicious windows).
    pub warnings: Diagnostics,
}

/// The tables of the theory passes (`None`: the pass did not apply or was skipped, see
/// [`Report::notes`]).
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct Report {
    /// Necessary length of every spec.
    pub horizons: horizon::HorizonTable,
    /// Riccati solution of every explorer model.
    pub riccati: Option<riccati::RiccatiTable>,
    /// Zero-order-hold discretisation of the relay and the explorer models.
    pub discretization: Option<discretize::DiscretizationTable>,
    /// Maximum dwell times and nᵢ.
    pub dwell: Option<dwell::DwellTable>,
    /// Theorem 4's conditions.
    pub theorem: Option<theorem::TheoremTable>,
    /// The expansion of `service` and the window checks.
    pub service: Option<service::ServiceTable>,
    /// Passes skipped and why, in pass order.
    pub notes: Vec<String>,
}

/// The numbers of one explorer model that the closed loop and the encoder use.
#[derive(Clone, Copy, Debug)]
pub struct ExplorerModel<'a> {
    /// Ā = e^{A T_s}.
    pub a_bar: &'a DMatrix<f64>,
    /// B̄ = ∫₀^{T_s} e^{As} ds B.
    pub b_bar: &'a DMatrix<f64>,
    /// The Riccati solution P.
    pub p: &'a DMatrix<f64>,
    /// K = BᵀP (uᵢ = K e₂ᵢ).
    pub gain: &'a DMatrix<f64>,
    /// Φ = e^{(A − BBᵀP) T_s}.
    pub phi: &'a DMatrix<f64>,
}

impl ExplorerModel<'_> {
    /// The estimate one sample later, x_g − Φ(x_g − x̂), when no service resets it (the
    /// estimate follows ė₂ = (A − BBᵀP)e₂ exactly between samples). `None` on a length mismatch.
    pub fn next_estimate(&self, x_g: &DVector<f64>, x_hat: &DVector<f64>) -> Option<DVector<f64>> {
        let n = self.phi.nrows();
        (x_g.len() == n && x_hat.len() == n).then(|| x_g - self.phi * (x_g - x_hat))
    }

    /// The explorer input uᵢ = K e₂ᵢ = Bᵀ P (x_g − x̂). `None` on a length mismatch.
    pub fn input(&self, x_g: &DVector<f64>, x_hat: &DVector<f64>) -> Option<DVector<f64>> {
        let n = self.gain.ncols();
        (x_g.len() == n && x_hat.len() == n).then(|| self.gain * (x_g - x_hat))
    }
}

impl Analysed {
    /// (Ā, B̄, P, K, Φ) of explorer `e`'s model, when all of them were computed.
    pub fn explorer_model(&self, e: ExplorerId) -> Option<ExplorerModel<'_>> {
        let model = self.mission.explorers.get(e.index())?.model;
        self.report.explorer_model(model)
    }
}

impl Report {
    /// The human-readable report printed by `mtlc check`.
    pub fn render_text(&self) -> String {
        render::render(self)
    }

    /// The relay's (Ā₀, B̄₀), when the relay and T_s are known.
    pub fn relay_discrete(&self) -> Option<(&DMatrix<f64>, &DMatrix<f64>)> {
        let r = self.discretization.as_ref()?.relay.as_ref()?;
        Some((&r.a_bar, &r.b_bar))
    }

    /// The Riccati solution of explorer model `id`.
    pub fn care(&self, id: ModelId) -> Option<&riccati::CareSolution> {
        self.riccati.as_ref()?.get(id).map(|r| &r.solution)
    }

    /// (Ā, B̄, P, K, Φ) of explorer model `id`, when all of them were computed.
    pub fn explorer_model(&self, id: ModelId) -> Option<ExplorerModel<'_>> {
        let d = self.discretization.as_ref()?.model(id)?;
        let care = self.care(id)?;
        Some(ExplorerModel {
            a_bar: &d.a_bar,
            b_bar: &d.b_bar,
            p: &care.p,
            gain: &care.gain,
            phi: d.phi.as_ref()?,
        })
    }

    /// nᵢ of explorer `e`, the largest number of samples between two services.
    pub fn dwell_steps(&self, e: ExplorerId) -> Option<u32> {
        self.dwell.as_ref()?.steps(e)
    }
}

/// Runs every theory pass.
pub fn analyse(mut mission: ir::Mission) -> Result<Analysed, Diagnostics> {
    let mut errors = validate(&mission);
    if !errors.is_empty() {
        return Err(errors);
    }
    let mut warnings = Diagnostics::new();
    let mut report = Report::default();
    let p = &mission.params;
    let uses_service = service::specs_use_service(&mission);
    let has_explorers = !mission.explorers.is_empty();

    if !mission.models.is_empty() {
        if p.k.is_none() {
            report.notes.push(skipped("riccati", &["k"]));
        } else {
            report.riccati = keep(riccati::riccati(&mission), &mut errors);
        }
    }
    let discrete_relay_only = mission.models.is_empty()
        && mission
            .relay
            .as_ref()
            .is_some_and(|r| r.model.time == ir::Time::Discrete);
    if mission.relay.is_some() || !mission.models.is_empty() {
        if p.ts.is_none() && !discrete_relay_only {
            report.notes.push(skipped("discretisation", &["Ts"]));
        } else {
            let ric = report.riccati.as_ref();
            report.discretization = keep(discretize::discretize(&mission, ric), &mut errors);
        }
    }
    let mut dwell_failed = false;
    if has_explorers {
        let missing = absent(&[
            ("Ts", p.ts.is_some()),
            ("VT", p.v_t.is_some()),
            ("goal", mission.goal.is_some()),
        ]);
        if missing.is_empty() || uses_service {
            let before = errors.len();
            report.dwell = keep(dwell::dwell(&mission), &mut errors);
            dwell_failed = errors.len() > before;
        } else {
            report.notes.push(skipped("dwell time", &missing));
        }
        match &report.riccati {
            Some(ric) => {
                let missing = absent(&[
                    ("R", p.comm_radius.is_some()),
                    ("eta", p.eta.is_some()),
                    ("VT", p.v_t.is_some()),
                    ("Rf", p.goal_radius.is_some()),
                    ("goal", mission.goal.is_some()),
                ]);
                if missing.is_empty() {
                    if let Some((table, w)) = keep(theorem::theorem4(&mission, ric), &mut errors) {
                        report.theorem = Some(table);
                        warnings.extend(w);
                    }
                } else {
                    report.notes.push(skipped("theorem 4", &missing));
                }
            }
            None => report
                .notes
                .push("theorem 4 skipped: it needs the Riccati solution".to_string()),
        }
    }
    if uses_service && dwell_failed {
        errors.extend(service::check_requirements(&mission));
    } else if uses_service || report.dwell.is_some() {
        let dwell = report.dwell.as_ref();
        if let Some((table, w)) = keep(service::expand_service(&mut mission, dwell), &mut errors) {
            report.service = Some(table);
            warnings.extend(w);
        }
        if report.service.as_ref().is_some_and(|s| s.eta.is_none()) {
            report
                .notes
                .push("window check skipped: parameter `eta` is not set".to_string());
        }
    }
    report.horizons = horizon::horizons(&mission);
    if errors.is_empty() {
        Ok(Analysed {
            mission,
            report,
            warnings,
        })
    } else {
        errors.extend(warnings);
        Err(errors)
    }
}

/// The table of a pass, or `None` with its errors moved into `errors`.
fn keep<T>(r: Result<T, Diagnostics>, errors: &mut Diagnostics) -> Option<T> {
    r.map_err(|e| errors.extend(e)).ok()
}

/// The names whose flag is false.
fn absent<'a>(checks: &[(&'a str, bool)]) -> Vec<&'a str> {
    checks
        .iter()
        .filter(|(_, present)| !present)
        .map(|(name, _)| *name)
        .collect()
}

/// The note of a pass skipped for missing parameters.
fn skipped(pass: &str, missing: &[&str]) -> String {
    let names: Vec<String> = missing.iter().map(|m| format!("`{m}`")).collect();
    let plural = if missing.len() == 1 { "" } else { "s" };
    format!(
        "{pass} skipped: parameter{plural} {} not set",
        names.join(", ")
    )
}

/// Rejects IR the passes cannot compute with: mis-shaped matrices (a bug of the lowering) and
/// non-finite entries.
fn validate(mission: &ir::Mission) -> Diagnostics {
    let mut out = Diagnostics::new();
    let models = mission
        .relay
        .iter()
        .map(|r| &r.model)
        .chain(mission.models.iter());
    for m in models {
        if let Some(d) = check_model(m) {
            out.push(d);
        }
    }
    for e in &mission.explorers {
        let Some(model) = mission.models.get(e.model.index()) else {
            out.push(bug(format!(
                "explorer `{}` refers to a missing model",
                e.name.value
            )));
            continue;
        };
        let goal_len = mission.goal.as_ref().map(|g| g.value.len());
        if goal_len.is_some_and(|len| len != model.n_states()) {
            out.push(bug(format!(
                "the goal does not have the state count of model `{}`",
                model.name.value
            )));
        }
    }
    out
}

/// A diagnostic for a model with mis-shaped or non-finite matrices.
fn check_model(m: &LinearModel) -> Option<Diagnostic> {
    let n = m.n_states();
    let shapes = [
        ("A", m.a.shape(), (n, n)),
        ("B", m.b.shape(), (n, m.n_inputs())),
        ("C", m.c.shape(), (m.n_outputs(), n)),
        ("D", m.d.shape(), (m.n_outputs(), m.n_inputs())),
    ];
    if let Some((name, got, want)) = shapes.iter().find(|(_, got, want)| got != want) {
        return Some(bug(format!(
            "matrix `{name}` of model `{}` is {}x{}, expected {}x{}",
            m.name.value, got.0, got.1, want.0, want.1
        )));
    }
    let bad = [("A", &m.a), ("B", &m.b), ("C", &m.c), ("D", &m.d)]
        .into_iter()
        .find(|(_, mat)| !linalg::all_finite(mat));
    bad.map(|(name, _)| {
        Diagnostic::error(
            codes::E0300_BAD_MODEL,
            format!(
                "matrix `{name}` of model `{}` has a non-finite entry",
                m.name.value
            ),
        )
        .with_label(m.span, "this model")
        .with_help("every matrix entry must be a finite number")
    })
}

/// An internal-invariant error.
fn bug(what: String) -> Diagnostic {
    Diagnostic::error(codes::E0000_BUG, format!("{what}; this is a bug in mtlc"))
        .with_help("please report this issue together with the mission file")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::horizon::Horizon;
    use crate::analysis::testing::{monitoring_mission, paper_mission};

    #[test]
    fn paper_mission_analyses_with_every_table() {
        let a = analyse(paper_mission()).unwrap();
        let r = &a.report;
        assert!(r.notes.is_empty(), "{:?}", r.notes);
        assert_eq!(r.dwell_steps(ExplorerId(0)), Some(6));
        assert_eq!(r.dwell_steps(ExplorerId(2)), Some(7));
        let em = r.explorer_model(ModelId(0)).unwrap();
        assert_eq!(em.phi.shape(), (4, 4));
        assert_eq!(em.gain.shape(), (2, 4));
        let (a0, b0) = r.relay_discrete().unwrap();
        assert_eq!(a0, &DMatrix::<f64>::identity(3, 3));
        assert_eq!(b0, &(DMatrix::<f64>::identity(3, 3) * 0.5));
        // 3 consensus warnings and the `service_paper` window warning; no errors.
        let got: Vec<_> = a.warnings.iter().map(|d| d.code).collect();
        assert_eq!(
            got,
            vec![
                codes::W0312_CONSENSUS,
                codes::W0312_CONSENSUS,
                codes::W0312_CONSENSUS,
                codes::W0313_WINDOW_TOO_LONG
            ]
        );
        assert!(service::service_nodes(&a.mission.formulas).is_empty());
        assert_eq!(
            r.horizons.get("main").map(|h| h.steps),
            Some(Horizon::Unbounded)
        );
    }

    #[test]
    fn phi_propagates_the_estimated_tracking_error() {
        // Φ must equal e^{(A − BBᵀP)T_s}; check against a fine explicit Euler integration.
        let a = analyse(paper_mission()).unwrap();
        let care = a.report.care(ModelId(0)).unwrap();
        let phi = a.report.explorer_model(ModelId(0)).unwrap().phi;
        let steps = 20_000;
        let h = 0.5 / f64::from(steps);
        let mut e = nalgebra::DVector::from_row_slice(&[10.0, -5.0, 1.0, 2.0]);
        let start = e.clone();
        for _ in 0..steps {
            e = &e + &care.closed_loop * &e * h;
        }
        assert!((phi * start - e).norm() < 1e-2);
    }

    #[test]
    fn estimate_converges_to_the_goal_without_services() {
        let a = analyse(paper_mission()).unwrap();
        let em = a.explorer_model(ExplorerId(1)).unwrap();
        let goal = DVector::zeros(4);
        let mut x_hat = DVector::from_row_slice(&[100.0, 150.0, 0.0, 0.0]);
        let u0 = em.input(&goal, &x_hat).unwrap();
        // The controller pulls towards the goal: u = Bᵀ P (x_g − x̂) points against x̂.
        assert!(u0[0] < 0.0 && u0[1] < 0.0);
        let start = x_hat.norm();
        for _ in 0..200 {
            x_hat = em.next_estimate(&goal, &x_hat).unwrap();
        }
        assert!(x_hat.norm() < 1e-6 * start);
        assert!(em.next_estimate(&DVector::zeros(3), &x_hat).is_none());
    }

    #[test]
    fn monitoring_only_mission_gets_only_horizons() {
        let a = analyse(monitoring_mission()).unwrap();
        let r = &a.report;
        assert!(r.riccati.is_none() && r.discretization.is_none() && r.dwell.is_none());
        assert!(r.notes.is_empty(), "{:?}", r.notes);
        assert!(a.warnings.is_empty());
        assert_eq!(
            r.horizons.get("low").map(|h| h.steps),
            Some(Horizon::Finite(3))
        );
        assert_eq!(r.horizons.get("low").and_then(|h| h.seconds), None);
        let mut m = monitoring_mission();
        m.params.ts = Some(ir::Spanned::new(0.25, crate::diag::Span::new(0, 1)));
        let a = analyse(m).unwrap();
        assert_eq!(
            a.report.horizons.get("low").and_then(|h| h.seconds),
            Some(0.75)
        );
        assert!(a.report.discretization.is_none() && a.report.notes.is_empty());
    }

    #[test]
    fn missing_parameters_skip_passes_with_notes() {
        let mut m = paper_mission();
        m.specs.clear();
        m.params.k = None;
        m.params.v_t = None;
        let a = analyse(m).unwrap();
        assert!(a.report.riccati.is_none() && a.report.dwell.is_none());
        assert_eq!(
            a.report.notes,
            vec![
                "riccati skipped: parameter `k` not set".to_string(),
                "dwell time skipped: parameter `VT` not set".to_string(),
                "theorem 4 skipped: it needs the Riccati solution".to_string(),
            ]
        );
        // The relay is still discretised; explorer models have no Φ without P.
        assert!(a.report.relay_discrete().is_some());
        assert!(a.report.explorer_model(ModelId(0)).is_none());
    }

    #[test]
    fn service_with_missing_dwell_parameters_is_an_error() {
        let mut m = paper_mission();
        m.params.v_t = None;
        let err = analyse(m).unwrap_err();
        assert!(
            err.iter()
                .any(|d| d.code == codes::E0304_BAD_PARAM && d.message.contains("`VT`"))
        );
    }

    #[test]
    fn unstabilisable_model_is_labelled_on_the_model() {
        let mut m = paper_mission();
        m.models[0].b = DMatrix::from_row_slice(4, 2, &[0.0; 8]);
        let err = analyse(m).unwrap_err();
        let d = err
            .iter()
            .find(|d| d.code == codes::E0302_NOT_STABILISABLE)
            .unwrap();
        assert_eq!(d.message, "model `ground` is not stabilisable");
        assert_eq!(d.labels[0].span, crate::diag::Span::new(100, 199));
        assert!(d.help.is_some());
    }

    #[test]
    fn non_positive_gain_is_an_error() {
        let mut m = paper_mission();
        m.params.k = Some(ir::Spanned::new(-1.0, crate::diag::Span::new(3, 4)));
        let err = analyse(m).unwrap_err();
        let d = err
            .iter()
            .find(|d| d.code == codes::E0301_BAD_GAIN)
            .unwrap();
        assert_eq!(d.labels[0].span, crate::diag::Span::new(3, 4));
    }

    #[test]
    fn mis_shaped_matrices_are_reported_not_panicked_on() {
        let mut m = paper_mission();
        m.models[0].b = DMatrix::zeros(3, 2);
        let err = analyse(m).unwrap_err();
        assert_eq!(err.iter().next().map(|d| d.code), Some(codes::E0000_BUG));
    }

    #[test]
    fn analysis_codes_are_in_their_range_and_unique() {
        let ids: Vec<&str> = codes::ANALYSIS.iter().map(|c| c.as_str()).collect();
        assert!(
            ids.iter()
                .all(|c| c.starts_with("E03") || c.starts_with("W03"))
        );
        let mut numbers: Vec<&str> = ids.iter().map(|c| &c[1..]).collect();
        numbers.sort_unstable();
        numbers.dedup();
        assert_eq!(numbers.len(), ids.len());
        assert!(codes::ANALYSIS.iter().all(|c| !c.summary().ends_with('.')));
    }

    #[test]
    fn report_serialises_and_renders_deterministically() {
        let a = analyse(paper_mission()).unwrap();
        let b = analyse(paper_mission()).unwrap();
        let ja = serde_json::to_string(&a.report).unwrap();
        assert_eq!(ja, serde_json::to_string(&b.report).unwrap());
        let v: serde_json::Value = serde_json::from_str(&ja).unwrap();
        assert_eq!(v["dwell"]["rows"][0]["n"], 6);
        assert_eq!(
            v["riccati"]["rows"][0]["p"].as_array().map(Vec::len),
            Some(4)
        );
        assert_eq!(v["horizons"]["rows"][0]["steps"], "unbounded");
        let text = a.report.render_text();
        assert_eq!(text, b.report.render_text());
        assert!(text.contains("0.2339  0.0000  0.2236  0.0000"), "{text}");
        assert!(text.contains("NOT held"), "{text}");
    }
}

#[cfg(test)]
mod snapshot_tests {
    use super::testing::paper_mission;

    #[test]
    fn paper_report_text() {
        let a = super::analyse(paper_mission()).unwrap();
        insta::assert_snapshot!(a.report.render_text());
    }
}
