//! mtlc: a compiler and checker for a metric temporal logic mission language, after Xu et al.,
//! "Controller Synthesis for Multi-Agent Systems with Intermittent Communication and Metric
//! Temporal Logic Specifications".
//!
//! The pipeline, one module per stage (see `ARCHITECTURE.md` for the stage table):
//!
//! ```text
//! text ─syntax::parse→ AST ─lower::lower→ ir::Mission ─analysis::analyse→ Analysed
//!      ─semantics (strong/weak, robustness, progression)   ─milp::encode→ milp::Model
//!      ─solve (branch-and-bound on Clarabel)               ─sim (closed loop, Algorithm 1)
//! ```
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod analysis;
pub mod cli;
pub mod diag;
#[cfg(feature = "highs")]
pub mod highs;
pub mod ir;
pub mod limits;
pub mod lower;
pub mod milp;
pub mod semantics;
pub mod sim;
pub mod solve;
pub mod syntax;
pub mod synth;

/// Parses, lowers and analyses a mission: the pipeline up to [`analysis::Analysed`], which every
/// later stage (trace checking, encoding, planning, simulation) starts from. Lowering warnings
/// are dropped; use [`syntax::parse`], [`lower::lower`] and [`analysis::analyse`] to keep them.
pub fn compile(src: &str) -> Result<analysis::Analysed, diag::Diagnostics> {
    let ast = syntax::parse(src)?;
    let lowered = lower::lower(&ast)?;
    analysis::analyse(lowered.mission)
}
