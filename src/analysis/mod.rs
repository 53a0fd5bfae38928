//! Theory passes over the lowered mission (Sections II–V of the paper).
//!
//! Consumes: an [`ir::Mission`]. Produces: [`Analysed`] — the mission with `service` expanded and
//! a [`Report`] of tables (necessary lengths, discretisations, Riccati solution, dwell-time
//! bounds, Theorem 4's conditions) — or the errors that make the theory inapplicable.

use crate::diag::Diagnostics;
use crate::ir;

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

/// The tables of the theory passes.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct Report {}

impl Report {
    /// The human-readable report printed by `mtlc check`.
    pub fn render_text(&self) -> String {
        String::new()
    }
}

/// Runs every theory pass.
pub fn analyse(mission: ir::Mission) -> Result<Analysed, Diagnostics> {
    Ok(Analysed {
        mission,
        report: Report::default(),
        warnings: Diagnostics::new(),
    })
}
