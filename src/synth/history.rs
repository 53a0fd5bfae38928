//! Atom truth values of a recorded trace, and the trace of a plan.
//!
//! Consumes: a mission and a trace (the simulator's [`sim::Trace`], or [`Samples`] from a CSV).
//! Produces: the encoder's history `history[atom][j]` for j = 0..=ℓ through
//! [`semantics::atoms::truth`](crate::semantics::atoms::truth) (and the atoms' robustness
//! `history_rho[atom][j]` and the scale of the numbers each compares, `history_scale[atom][j]`),
//! and a [`sim::Trace`] of a plan
//! (relay outputs and inputs, explorers' predicted estimates) in the trace format, so the same
//! checker reads plans, simulations and user traces.

use std::collections::BTreeSet;

use nalgebra::DVector;

use crate::diag::{Diagnostic, Diagnostics, codes};
use crate::ir::Mission;
use crate::semantics::atoms::{self, Samples};
use crate::semantics::trace::column_name;
use crate::sim;

/// The [`Samples`] of every signal the mission's atoms read, taken from `trace`'s columns
/// (named as in `docs/trace-format.md`).
pub fn samples_of(mission: &Mission, trace: &sim::Trace) -> Result<Samples, Diagnostics> {
    let mut wanted = BTreeSet::new();
    for atom in mission.formulas.atoms() {
        wanted.extend(atoms::signals_of(&atom.kind, &mission.regions));
    }
    let mut samples = Samples::new(trace.len());
    let mut errors = Diagnostics::new();
    for sig in wanted {
        let name = match column_name(mission, sig) {
            Ok(n) => n,
            Err(e) => {
                errors.push(e);
                continue;
            }
        };
        match trace.column(&name) {
            Some(values) => {
                if let Err(e) = samples.insert(sig, values) {
                    errors.push(e);
                }
            }
            None => errors.push(
                Diagnostic::error(
                    codes::E0672_TRACE_COLUMN,
                    format!("the planned or simulated trace has no column `{name}`"),
                )
                .with_help("only relay outputs and explorer estimates and outputs are recorded; plain signals cannot be planned"),
            ),
        }
    }
    if errors.is_empty() {
        Ok(samples)
    } else {
        Err(errors)
    }
}

/// `history[atom][j]`: the truth value of every atom of the mission at every sample of
/// `samples` (rows 0..=ℓ of the trace so far).
pub fn history_truth(mission: &Mission, samples: &Samples) -> Result<Vec<Vec<bool>>, Diagnostics> {
    let mut out = Vec::with_capacity(mission.formulas.atoms().len());
    for atom in mission.formulas.atoms() {
        out.push(atoms::truth(&atom.kind, &mission.regions, samples)?);
    }
    Ok(out)
}

/// `history_rho[atom][j]`: the robustness of every atom at every sample of `samples`.
pub fn history_robustness(
    mission: &Mission,
    samples: &Samples,
) -> Result<Vec<Vec<f64>>, Diagnostics> {
    let mut out = Vec::with_capacity(mission.formulas.atoms().len());
    for atom in mission.formulas.atoms() {
        out.push(atoms::robustness(&atom.kind, &mission.regions, samples)?);
    }
    Ok(out)
}

/// `history_scale[atom][j]`: the magnitude of the numbers every atom compares at every sample
/// of `samples` ([`atoms::scale`]), the scale of its tolerant reading.
pub fn history_scale(mission: &Mission, samples: &Samples) -> Result<Vec<Vec<f64>>, Diagnostics> {
    let mut out = Vec::with_capacity(mission.formulas.atoms().len());
    for atom in mission.formulas.atoms() {
        out.push(atoms::scale(&atom.kind, &mission.regions, samples)?);
    }
    Ok(out)
}

/// [`history_scale`] of the simulator's trace so far.
pub fn history_scale_of_trace(
    mission: &Mission,
    trace: &sim::Trace,
) -> Result<Vec<Vec<f64>>, Diagnostics> {
    let samples = samples_of(mission, trace)?;
    history_scale(mission, &samples)
}

/// [`history_robustness`] of the simulator's trace so far.
pub fn history_robustness_of_trace(
    mission: &Mission,
    trace: &sim::Trace,
) -> Result<Vec<Vec<f64>>, Diagnostics> {
    let samples = samples_of(mission, trace)?;
    history_robustness(mission, &samples)
}

/// [`history_truth`] of the simulator's trace so far.
pub fn history_of_trace(
    mission: &Mission,
    trace: &sim::Trace,
) -> Result<Vec<Vec<bool>>, Diagnostics> {
    let samples = samples_of(mission, trace)?;
    history_truth(mission, &samples)
}

/// The trace of a plan: row j holds `time = j·ts`, the relay outputs `outputs[j]`, the input
/// `inputs[j]` (zero past the last input) and, per explorer i, `estimates[j][i]` as both the
/// estimate `i.est.*` and the output `i.*` (a plan knows only the predicted estimates).
pub fn plan_trace(
    mission: &Mission,
    ts: f64,
    outputs: &[DVector<f64>],
    inputs: &[DVector<f64>],
    estimates: &[Vec<DVector<f64>>],
) -> Result<sim::Trace, Diagnostics> {
    let relay = mission.relay.as_ref().ok_or_else(|| {
        Diagnostics::from(
            Diagnostic::error(codes::E0401_NO_RELAY, "the mission declares no relay agent")
                .with_help("declare the relay whose inputs the plan computes"),
        )
    })?;
    let mut cols = vec!["time".to_owned()];
    cols.extend(
        relay
            .model
            .outputs
            .iter()
            .map(|o| format!("relay.{}", o.value)),
    );
    cols.extend(
        relay
            .model
            .inputs
            .iter()
            .map(|u| format!("relay.u.{}", u.value)),
    );
    for e in &mission.explorers {
        let outs = &mission.model_of(e).outputs;
        cols.extend(outs.iter().map(|o| format!("{}.{}", e.name.value, o.value)));
        cols.extend(
            outs.iter()
                .map(|o| format!("{}.est.{}", e.name.value, o.value)),
        );
    }
    let width = cols.len();
    let mut trace = sim::Trace::new(cols);
    let n_inputs = relay.model.n_inputs();
    for (j, y) in outputs.iter().enumerate() {
        let mut row = Vec::with_capacity(width);
        row.push(j as f64 * ts);
        row.extend(y.iter().copied());
        match inputs.get(j) {
            Some(u) => row.extend(u.iter().copied()),
            None => row.extend(std::iter::repeat_n(0.0, n_inputs)),
        }
        for (i, e) in mission.explorers.iter().enumerate() {
            let n_out = mission.model_of(e).n_outputs();
            let est = estimates
                .get(j)
                .and_then(|r| r.get(i))
                .filter(|v| v.len() == n_out);
            let Some(est) = est else {
                return Err(Diagnostics::from(super::bug(format!(
                    "no predicted estimate of explorer `{}` at index {j}",
                    e.name.value
                ))));
            };
            row.extend(est.iter().copied());
            row.extend(est.iter().copied());
        }
        trace.push_row(row);
    }
    Ok(trace)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::front;

    const SRC: &str = "param Ts = 1; param N = 2;
relay { states x; inputs u; outputs x; A = [0]; B = [1]; C = [1]; x0 = [0]; bounds inputs in [-1, 1]; }
region right = box(lo [1], hi [5]);
spec s = F[0, 2] (relay in right) & G (relay.x >= -1);";

    #[test]
    fn history_follows_the_trace() {
        let m = front(SRC).unwrap().mission;
        let ys: Vec<DVector<f64>> = [0.0, 2.0, -3.0]
            .iter()
            .map(|&v| DVector::from_element(1, v))
            .collect();
        let t = plan_trace(&m, 1.0, &ys, &[], &[vec![], vec![], vec![]]).unwrap();
        assert_eq!(t.column("relay.u.u"), Some(vec![0.0, 0.0, 0.0]));
        let h = history_of_trace(&m, &t).unwrap();
        assert_eq!(h.len(), m.formulas.atoms().len());
        let mut rows: Vec<Vec<bool>> = h.clone();
        rows.sort();
        assert_eq!(
            rows,
            vec![vec![false, true, false], vec![true, true, false]]
        );
    }
}
