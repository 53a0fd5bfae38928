//! The Clarabel relaxation: the only file that talks to Clarabel.
//!
//! Consumes: a [`Model`] (binaries relaxed to their bounds). Produces: a
//! [`ClarabelRelaxation`] that assembles `P, q, A, b` and the cones once and afterwards only
//! rewrites `b` when the search changes variable bounds.
//!
//! Clarabel solves `min ½xᵀPx + qᵀx  s.t.  Ax + s = b, s ∈ K`. Rows map to cones as follows:
//! equality rows form one zero cone; `≤` rows and the finite variable bounds (`x ≤ hi` as
//! `x + s = hi`, `x ≥ lo` as `−x + s = −lo`) form one nonnegative cone; each second-order cone
//! `‖xs‖₂ ≤ t` becomes `s = (t, xs) ∈ SOC` with `A = −(coefficients)` and `b = constants`. The
//! sparsity pattern never changes after construction, which is what Clarabel requires for
//! `update_b`: presolve is off and structural zeros are kept (chordal decomposition only exists
//! with Clarabel's `sdp` feature, which mtlc does not enable).
//!
//! A deadline ([`Relaxation::set_deadline`]) becomes Clarabel's `time_limit` for each solve
//! (the time left when the solve starts; Clarabel compares it with its own solve time at every
//! iteration); a solve that starts past it is not run. Either way the outcome is
//! [`RelaxStatus::TimeLimit`], also when Clarabel's post-processing turned the stopped iterate
//! into an `Almost*` status: a stopped solve proves nothing. Without a deadline `time_limit`
//! stays infinite, as built.

use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

use crate::diag::{Diagnostic, codes};
use crate::milp::{Model, Sense};
use crate::solve::relaxation::{RelaxOutcome, RelaxStatus, Relaxation};

/// Where the bound rows of one variable live in `b`.
#[derive(Clone, Copy, Debug, Default)]
struct BoundRows {
    /// Row of `x ≤ hi`.
    upper: Option<usize>,
    /// Row of `−x ≤ −lo`.
    lower: Option<usize>,
}

/// A Clarabel solver built once for a model; bounds change by rewriting `b`.
pub struct ClarabelRelaxation {
    solver: DefaultSolver<f64>,
    /// Solves stop once this instant has passed ([`Relaxation::set_deadline`]).
    deadline: Option<Instant>,
    n: usize,
    b: Vec<f64>,
    bounds: Vec<BoundRows>,
    objective_constant: f64,
}

/// Triplets of `A` with `b` and the cone list, assembled row by row.
#[derive(Default)]
struct Assembly {
    rows: Vec<usize>,
    cols: Vec<usize>,
    vals: Vec<f64>,
    b: Vec<f64>,
}

impl Assembly {
    /// Appends the row `Σ coef·x + s = rhs` and returns its index.
    fn push(&mut self, terms: impl IntoIterator<Item = (usize, f64)>, rhs: f64) -> usize {
        let r = self.b.len();
        for (c, v) in terms {
            self.rows.push(r);
            self.cols.push(c);
            self.vals.push(v);
        }
        self.b.push(rhs);
        r
    }
}

fn setup_error(what: impl std::fmt::Display) -> Diagnostic {
    Diagnostic::error(
        codes::E0601_SOLVER_SETUP,
        format!("the interior-point solver rejected the relaxation: {what}"),
    )
    .with_help("check the model for non-finite coefficients or bounds (`mtlc emit` prints it)")
}

impl ClarabelRelaxation {
    /// Assembles the relaxation of `model` with feasibility and gap tolerance `tol` and at most
    /// `max_iter` interior-point iterations per solve. Bounds passed to [`Relaxation::solve`]
    /// must be finite exactly where the model's bounds are finite.
    pub fn new(model: &Model, tol: f64, max_iter: u32) -> Result<Self, Diagnostic> {
        let n = model.vars.len();
        let mut asm = Assembly::default();
        let mut cones: Vec<SupportedConeT<f64>> = Vec::new();

        let eq_rows = model.rows.iter().filter(|r| r.sense == Sense::Eq);
        for row in eq_rows {
            let terms = row.expr.terms().iter().map(|(v, c)| (v.index(), *c));
            asm.push(terms, row.rhs - row.expr.constant_part());
        }
        let n_eq = asm.b.len();
        if n_eq > 0 {
            cones.push(SupportedConeT::ZeroConeT(n_eq));
        }

        for row in model.rows.iter().filter(|r| r.sense == Sense::Le) {
            let terms = row.expr.terms().iter().map(|(v, c)| (v.index(), *c));
            asm.push(terms, row.rhs - row.expr.constant_part());
        }
        for cone in model.cones.iter().filter(|c| c.xs.is_empty()) {
            let terms = cone.t.terms().iter().map(|(v, c)| (v.index(), -*c));
            asm.push(terms, cone.t.constant_part());
        }
        let mut bounds = vec![BoundRows::default(); n];
        for (j, var) in model.vars.iter().enumerate() {
            if var.hi.is_finite() {
                bounds[j].upper = Some(asm.push([(j, 1.0)], var.hi));
            }
            if var.lo.is_finite() {
                bounds[j].lower = Some(asm.push([(j, -1.0)], -var.lo));
            }
        }
        let n_nonneg = asm.b.len() - n_eq;
        if n_nonneg > 0 {
            cones.push(SupportedConeT::NonnegativeConeT(n_nonneg));
        }

        for cone in model.cones.iter().filter(|c| !c.xs.is_empty()) {
            for e in std::iter::once(&cone.t).chain(cone.xs.iter()) {
                let terms = e.terms().iter().map(|(v, c)| (v.index(), -*c));
                asm.push(terms, e.constant_part());
            }
            cones.push(SupportedConeT::SecondOrderConeT(cone.xs.len() + 1));
        }

        let mut q = vec![0.0; n];
        for (v, c) in model.objective.linear.terms() {
            q[v.index()] += c;
        }
        let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
        for &(a, b, c) in &model.objective.quadratic {
            let (i, j) = (a.index().min(b.index()), a.index().max(b.index()));
            pi.push(i);
            pj.push(j);
            pv.push(if i == j { 2.0 * c } else { c });
        }

        let objective_constant = model.objective.linear.constant_part();
        if n == 0 {
            return Err(setup_error("the model has no variables"));
        }
        let m = asm.b.len();
        let p = CscMatrix::new_from_triplets(n, n, pi, pj, pv);
        let a = CscMatrix::new_from_triplets(m, n, asm.rows, asm.cols, asm.vals);
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .tol_feas(tol)
            .tol_gap_abs(tol)
            .tol_gap_rel(tol)
            .max_iter(max_iter)
            .build()
            .map_err(setup_error)?;
        let solver =
            DefaultSolver::new(&p, &q, &a, &asm.b, &cones, settings).map_err(setup_error)?;
        Ok(Self {
            solver,
            deadline: None,
            n,
            b: asm.b,
            bounds,
            objective_constant,
        })
    }

    /// Writes the bounds into `b`; an error names the first bound that has no row.
    fn write_bounds(&mut self, lo: &[f64], hi: &[f64]) -> Result<(), String> {
        if lo.len() != self.n || hi.len() != self.n {
            return Err(format!(
                "bounds of length {}/{} for {} variables",
                lo.len(),
                hi.len(),
                self.n
            ));
        }
        for (j, rows) in self.bounds.iter().enumerate() {
            match rows.upper {
                Some(r) if hi[j].is_finite() => self.b[r] = hi[j],
                None if hi[j] == f64::INFINITY => {}
                _ => return Err(format!("upper bound {} of variable {j} has no row", hi[j])),
            }
            match rows.lower {
                Some(r) if lo[j].is_finite() => self.b[r] = -lo[j],
                None if lo[j] == f64::NEG_INFINITY => {}
                _ => return Err(format!("lower bound {} of variable {j} has no row", lo[j])),
            }
        }
        Ok(())
    }
}

impl Relaxation for ClarabelRelaxation {
    fn n_vars(&self) -> usize {
        self.n
    }

    fn solve(&mut self, lo: &[f64], hi: &[f64]) -> RelaxOutcome {
        let time_limit = match self.deadline {
            None => f64::INFINITY,
            Some(d) => match d.checked_duration_since(Instant::now()) {
                Some(left) if !left.is_zero() => left.as_secs_f64(),
                _ => return RelaxOutcome::out_of_time(self.n, 0),
            },
        };
        self.solve_within(lo, hi, time_limit)
    }

    fn set_deadline(&mut self, deadline: Option<Instant>) {
        self.deadline = deadline;
    }
}

/// The relaxation status of a Clarabel status, and whether the solve reached only reduced
/// accuracy. `out_of_time`: Clarabel's solve time exceeded its `time_limit`, so an `Almost*`
/// status is the post-processed iterate of a solve the limit stopped, which proves nothing.
fn classify(status: SolverStatus, out_of_time: bool) -> (RelaxStatus, bool) {
    match status {
        SolverStatus::Solved => (RelaxStatus::Optimal, false),
        SolverStatus::MaxTime => (RelaxStatus::TimeLimit, false),
        SolverStatus::AlmostSolved
        | SolverStatus::AlmostPrimalInfeasible
        | SolverStatus::AlmostDualInfeasible
            if out_of_time =>
        {
            (RelaxStatus::TimeLimit, false)
        }
        SolverStatus::AlmostSolved => (RelaxStatus::Optimal, true),
        SolverStatus::PrimalInfeasible => (RelaxStatus::Infeasible, false),
        SolverStatus::AlmostPrimalInfeasible => (RelaxStatus::Infeasible, true),
        SolverStatus::DualInfeasible => (RelaxStatus::Unbounded, false),
        SolverStatus::AlmostDualInfeasible => (RelaxStatus::Unbounded, true),
        SolverStatus::Unsolved => (RelaxStatus::Failed("not solved".into()), false),
        SolverStatus::MaxIterations => (RelaxStatus::Failed("iteration limit".into()), false),
        SolverStatus::NumericalError => (RelaxStatus::Failed("numerical error".into()), false),
        SolverStatus::InsufficientProgress => {
            (RelaxStatus::Failed("insufficient progress".into()), false)
        }
        SolverStatus::CallbackTerminated => {
            (RelaxStatus::Failed("terminated by callback".into()), false)
        }
    }
}

impl ClarabelRelaxation {
    /// One solve with Clarabel's `time_limit` set to `time_limit` seconds (infinite: none).
    fn solve_within(&mut self, lo: &[f64], hi: &[f64], time_limit: f64) -> RelaxOutcome {
        let n = self.n;
        if let Err(what) = self.write_bounds(lo, hi) {
            return RelaxOutcome::without_point(RelaxStatus::Failed(what), n);
        }
        let solver = &mut self.solver;
        if let Err(e) = solver.update_b(&self.b) {
            return RelaxOutcome::without_point(RelaxStatus::Failed(e.to_string()), n);
        }
        if solver.settings().time_limit != time_limit {
            let mut settings = solver.settings().clone();
            settings.time_limit = time_limit;
            if let Err(e) = solver.update_settings(settings) {
                return RelaxOutcome::without_point(RelaxStatus::Failed(e.to_string()), n);
            }
        }
        solver.solve();
        let sol = &solver.solution;
        let (status, inaccurate) = classify(sol.status, sol.solve_time > time_limit);
        let iterations = u64::from(sol.iterations);
        if status == RelaxStatus::TimeLimit {
            return RelaxOutcome::out_of_time(n, iterations);
        }
        if status != RelaxStatus::Optimal {
            let mut out = RelaxOutcome::without_point(status, n);
            out.inaccurate = inaccurate;
            out.iterations = iterations;
            return out;
        }
        RelaxOutcome {
            status,
            x: sol.x.clone(),
            objective: sol.obj_val + self.objective_constant,
            inaccurate,
            iterations,
        }
    }
}

#[cfg(test)]
mod tests {
    use std::time::{Duration, Instant};

    use super::{ClarabelRelaxation, classify};
    use crate::solve::fixtures::{RelayLike, relay_like};
    use crate::solve::relaxation::{RelaxStatus, Relaxation};
    use clarabel::solver::SolverStatus;

    fn relay() -> (ClarabelRelaxation, Vec<f64>, Vec<f64>) {
        let model = relay_like(&RelayLike::default());
        assert!(
            !model.cones.is_empty(),
            "the speed cones make it a conic model"
        );
        let lo = model.vars.iter().map(|v| v.lo).collect();
        let hi = model.vars.iter().map(|v| v.hi).collect();
        let relax = ClarabelRelaxation::new(&model, 1e-7, 100).expect("assembles");
        (relax, lo, hi)
    }

    #[test]
    fn a_past_deadline_stops_clarabel_and_proves_nothing() {
        let (mut relax, lo, hi) = relay();
        let truth = relax.solve(&lo, &hi);
        assert_eq!(truth.status, RelaxStatus::Optimal);
        relax.set_deadline(Some(Instant::now()));
        let stopped = relax.solve(&lo, &hi);
        assert_eq!(stopped.status, RelaxStatus::TimeLimit);
        assert_eq!(stopped.objective, f64::NEG_INFINITY);
        // Clarabel's own limit: a zero `time_limit` stops it at its first iteration check.
        let own = relax.solve_within(&lo, &hi, 0.0);
        assert_eq!(own.status, RelaxStatus::TimeLimit);
        assert!(own.iterations < truth.iterations, "{}", own.iterations);
        assert_eq!(own.objective, f64::NEG_INFINITY);
        relax.set_deadline(Some(Instant::now() + Duration::from_secs(3600)));
        let later = relax.solve(&lo, &hi);
        assert_eq!(
            later, truth,
            "a deadline that does not bind changes nothing"
        );
        relax.set_deadline(None);
        assert_eq!(relax.solve(&lo, &hi), truth);
    }

    #[test]
    fn a_stopped_iterate_is_never_a_proof() {
        for status in [
            SolverStatus::AlmostSolved,
            SolverStatus::AlmostPrimalInfeasible,
            SolverStatus::AlmostDualInfeasible,
            SolverStatus::MaxTime,
        ] {
            assert_eq!(
                classify(status, true).0,
                RelaxStatus::TimeLimit,
                "{status:?}"
            );
        }
        assert_eq!(
            classify(SolverStatus::MaxTime, false).0,
            RelaxStatus::TimeLimit
        );
        assert_eq!(
            classify(SolverStatus::AlmostPrimalInfeasible, false),
            (RelaxStatus::Infeasible, true)
        );
        assert_eq!(
            classify(SolverStatus::AlmostSolved, false),
            (RelaxStatus::Optimal, true)
        );
        // A full convergence is a proof even when it came after the limit.
        assert_eq!(
            classify(SolverStatus::Solved, true),
            (RelaxStatus::Optimal, false)
        );
        assert_eq!(
            classify(SolverStatus::PrimalInfeasible, true),
            (RelaxStatus::Infeasible, false)
        );
    }
}
