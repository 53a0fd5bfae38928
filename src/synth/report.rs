//! Closed-loop verdicts: the realised relay trajectory against φ and the paper's bounds.
//!
//! Consumes: an [`Analysed`] mission, the planned spec and a [`SimResult`]. Produces a
//! [`SimulationReport`]: the checker's verdict (strong/weak) and robustness of φ on the realised
//! trace, per explorer the largest service gap against nᵢ, the largest ‖e₁ᵢ‖ against V_T and the
//! final ‖eᵢ‖ against Λ(ρ*), N̄ and the cumulative effort; as text and JSON, both deterministic
//! (no solve times).

use std::fmt::Write as _;

use crate::analysis::Analysed;
use crate::diag::Diagnostics;
use crate::ir::{ExplorerId, SpecId};
use crate::semantics::check::check_samples;
use crate::semantics::{Robustness, Verdict};
use crate::sim::SimResult;

use super::fmt_num;
use super::history::samples_of;

/// One explorer's closed-loop figures and the bounds they are compared with.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ExplorerVerdict {
    /// The explorer's name.
    pub name: String,
    /// Number of services.
    pub services: usize,
    /// Largest gap between services (counting from step 0), in samples.
    pub largest_gap: usize,
    /// Samples since the last service at the end.
    pub open_gap: usize,
    /// nᵢ from the dwell-time analysis.
    pub dwell_bound: Option<u32>,
    /// Whether `max(largest_gap, open_gap) ≤ nᵢ` (a run that ends long after the last service
    /// has missed one too).
    pub gap_ok: Option<bool>,
    /// Largest ‖e₁ᵢ‖ recorded.
    pub max_e1: f64,
    /// Whether `max_e1 ≤ V_T`.
    pub e1_ok: Option<bool>,
    /// ‖eᵢ‖ at the end.
    pub final_error: f64,
    /// Λ(ρ*), the ultimate bound of ‖eᵢ‖ (Theorem 4).
    #[serde(serialize_with = "crate::ir::print::ser_opt_number")]
    pub lambda_rho_star: Option<f64>,
    /// Whether `final_error ≤ Λ(ρ*)`.
    pub final_ok: Option<bool>,
}

/// The verdicts of a closed-loop run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SimulationReport {
    /// The planned spec.
    pub spec: String,
    /// Why the run stopped, and at which step.
    pub termination: String,
    /// The last step.
    pub last_step: usize,
    /// Samples recorded.
    pub samples: usize,
    /// φ on the realised trace.
    pub verdict: Verdict,
    /// Whether φ is weakly satisfied (up to [`super::CHECK_TOL`] relative, [`super::recheck`]).
    pub weakly_satisfied: bool,
    /// Whether φ is strongly satisfied.
    pub strongly_satisfied: bool,
    /// The robustness pair of φ.
    pub robustness: Robustness,
    /// V_T, when given.
    pub v_t: Option<f64>,
    /// Per explorer.
    pub explorers: Vec<ExplorerVerdict>,
    /// N̄, the first step at which every explorer was within R_f.
    pub n_bar: Option<usize>,
    /// Σ ‖u₀^j‖₁ up to N̄.
    pub effort_l1: f64,
    /// Σ ‖u₀^j‖₂ up to N̄.
    pub effort_l2: f64,
    /// Number of solves.
    pub solves: usize,
    /// Number of failed solves.
    pub failed_solves: usize,
}

impl SimulationReport {
    /// Checks the run `result` of `spec` in `analysed`.
    pub fn new(analysed: &Analysed, spec: SpecId, result: &SimResult) -> Result<Self, Diagnostics> {
        let m = &analysed.mission;
        let specs: Vec<&crate::ir::Spec> = m.specs.get(spec.index()).into_iter().collect();
        let samples = samples_of(m, &result.trace)?;
        let times = result.trace.column("time").unwrap_or_default();
        let report = check_samples(m, &samples, Some(&times), &specs)?;
        let sr = report.specs.into_iter().next().ok_or_else(|| {
            Diagnostics::from(super::bug("the checker returned no verdict".into()))
        })?;
        let weakly_satisfied = match specs.first() {
            Some(s) => super::recheck(m, &samples, s, &sr)?.satisfied,
            None => return Err(super::bug("the checked spec vanished".into()).into()),
        };
        let v_t = m.params.v_t.as_ref().map(|v| v.value);
        let theorem = analysed.report.theorem.as_ref();
        let explorers = result
            .explorers
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let id = ExplorerId::from_index(i);
                let dwell = analysed.report.dwell_steps(id);
                let lambda = theorem
                    .and_then(|t| t.explorers.iter().find(|b| b.explorer == id))
                    .map(|b| b.lambda_rho_star);
                ExplorerVerdict {
                    name: s.name.clone(),
                    services: s.service_instants.len(),
                    largest_gap: s.largest_gap,
                    open_gap: s.open_gap,
                    dwell_bound: dwell,
                    gap_ok: dwell.map(|n| s.largest_gap.max(s.open_gap) <= n as usize),
                    max_e1: s.max_e1,
                    e1_ok: v_t.map(|v| s.max_e1 <= v),
                    final_error: s.final_error,
                    lambda_rho_star: lambda,
                    final_ok: lambda.map(|l| s.final_error <= l),
                }
            })
            .collect();
        Ok(Self {
            spec: sr.name.clone(),
            termination: result.stop.name().to_owned(),
            last_step: result.stop.step(),
            samples: result.trace.len(),
            weakly_satisfied,
            strongly_satisfied: sr.verdict.strong(),
            verdict: sr.verdict,
            robustness: sr.robustness,
            v_t,
            explorers,
            n_bar: result.n_bar,
            effort_l1: result.effort_l1,
            effort_l2: result.effort_l2,
            solves: result.solves.len(),
            failed_solves: result.solves.iter().filter(|s| s.failure.is_some()).count(),
        })
    }

    /// The human-readable verdicts.
    pub fn render_text(&self) -> String {
        let yes = |b: bool| if b { "yes" } else { "no" };
        let ok = |b: Option<bool>| match b {
            Some(true) => "ok",
            Some(false) => "EXCEEDED",
            None => "-",
        };
        let mut s = String::new();
        let _ = writeln!(
            s,
            "spec `{}` on the realised trace ({} samples): {} (weakly satisfied within 1e-6 relative: {}, strongly: {})",
            self.spec,
            self.samples,
            self.verdict.as_str(),
            yes(self.weakly_satisfied),
            yes(self.strongly_satisfied)
        );
        let _ = writeln!(
            s,
            "robustness: [{}, {}]",
            fmt_num(self.robustness.strong),
            fmt_num(self.robustness.weak)
        );
        let _ = writeln!(
            s,
            "{:<10} {:>8} {:>7} {:>4} {:>9} {:>10} {:>9} {:>10} {:>10} {:>9}",
            "explorer", "max gap", "n_i", "", "max ‖e1‖", "V_T", "", "final ‖e‖", "Λ(ρ*)", ""
        );
        for e in &self.explorers {
            let _ = writeln!(
                s,
                "{:<10} {:>8} {:>7} {:>4} {:>9.4} {:>10} {:>9} {:>10.4} {:>10} {:>9}",
                e.name,
                e.largest_gap.max(e.open_gap),
                e.dwell_bound.map_or("-".to_owned(), |n| n.to_string()),
                ok(e.gap_ok),
                e.max_e1,
                self.v_t.map_or("-".to_owned(), fmt_num),
                ok(e.e1_ok),
                e.final_error,
                e.lambda_rho_star.map_or("-".to_owned(), fmt_num),
                ok(e.final_ok)
            );
        }
        s
    }

    /// The verdicts as pretty JSON with a final newline.
    pub fn to_json(&self) -> String {
        let mut t = serde_json::to_string_pretty(self).unwrap_or_default();
        t.push('\n');
        t
    }
}
