//! The JSON form of a [`Model`], for tools outside mtlc (and the only file format that carries
//! second-order cones).
//!
//! Consumes: a valid [`Model`] (any: linear, conic, quadratic). Produces: pretty-printed JSON,
//! keys in a fixed order, numbers in their shortest round-trip form:
//!
//! ```text
//! { "format": "mtlc-milp", "version": 1, "summary": {variables, binaries, rows, cones, nonzeros},
//!   "model": {
//!     "vars":  [ {"name", "kind": "continuous"|"binary", "lo": number|null, "hi": number|null} ],
//!     "rows":  [ {"name", "origin": {"role", "node": int|null, "time": int|null},
//!                 "expr": {"terms": [[var, coef], …], "constant"}, "sense": "le"|"eq", "rhs"} ],
//!     "cones": [ {"name", "origin", "t": expr, "xs": [expr, …]} ],
//!     "objective": {"linear": expr, "quadratic": [[i, j, q], …]} } }
//! ```
//!
//! Variables are referred to by their index in `vars`. A `null` lower bound is −∞ and a `null`
//! upper bound is +∞ (JSON has no infinities; every other number is finite after
//! [`Model::validate`]). A row reads `Σ coef·var + constant (≤|=) rhs`; a cone
//! `‖(xs…)‖₂ ≤ t`; the objective is minimised, `linear + Σ q·vᵢ·vⱼ`.

use super::model::{Model, Summary};
use crate::diag::{Diagnostic, codes};

/// Version of the JSON schema above.
pub const JSON_VERSION: u32 = 1;

#[derive(serde::Serialize)]
struct Document<'a> {
    format: &'static str,
    version: u32,
    summary: Summary,
    model: &'a Model,
}

/// The JSON form of `model` (see the module docs). Fails on an invalid model
/// ([`Model::validate`]).
pub fn to_json(model: &Model) -> Result<String, Diagnostic> {
    model.validate()?;
    let doc = Document {
        format: "mtlc-milp",
        version: JSON_VERSION,
        summary: model.summary(),
        model,
    };
    serde_json::to_string_pretty(&doc)
        .map(|mut s| {
            s.push('\n');
            s
        })
        .map_err(|e| {
            Diagnostic::error(codes::E0000_BUG, format!("cannot serialise the model: {e}"))
                .with_help(
                    "this is a bug in mtlc: please report it with the mission that produced it",
                )
        })
}
