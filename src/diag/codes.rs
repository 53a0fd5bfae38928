//! The registry of diagnostic codes. Every code is declared here once, with a one-line meaning,
//! so `docs/errors.md` and the stage table in `ARCHITECTURE.md` can be checked against it.
//!
//! Ranges: E01xx syntax, E02xx names/types/dimensions, E03xx analysis (theory), E04xx encoding,
//! E05xx traces (CSV), E06xx solving and simulation.
//! Warnings use the same number with a `W` prefix (W0301) and live in their stage's section.

use std::fmt;

/// A stable diagnostic code such as `E0201`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Code {
    id: &'static str,
    summary: &'static str,
}

impl Code {
    /// Declares a code (use only in this module).
    const fn new(id: &'static str, summary: &'static str) -> Self {
        Self { id, summary }
    }

    /// The code text, e.g. `E0201`.
    pub fn as_str(self) -> &'static str {
        self.id
    }

    /// One-line meaning of the code.
    pub fn summary(self) -> &'static str {
        self.summary
    }
}

impl fmt::Display for Code {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.id)
    }
}

impl serde::Serialize for Code {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.id)
    }
}

/// Internal invariant failure: a bug in mtlc.
pub const E0000_BUG: Code = Code::new("E0000", "internal error (a bug in mtlc)");

// ---- E01xx: syntax (owned by `syntax`) ----

/// The codes of this section.
pub const SYNTAX: &[Code] = &[];

// ---- E02xx: names, types and dimensions (owned by `lower`) ----

/// The codes of this section.
pub const NAMES: &[Code] = &[];

// ---- E03xx: analyses (owned by `analysis`) ----

/// The codes of this section.
pub const ANALYSIS: &[Code] = &[];

// ---- E04xx: encoding (owned by `milp::encode`) ----

/// The codes of this section.
pub const ENCODING: &[Code] = &[];

// ---- E05xx: traces (owned by `semantics::trace`) ----

/// The codes of this section.
pub const TRACE: &[Code] = &[];

// ---- E06xx: solving and simulation (owned by `solve`, `sim`) ----

/// The interior-point solver rejected the assembled relaxation (bad dimensions or settings).
pub const E0601_SOLVER_SETUP: Code = Code::new("E0601", "the solver rejected the relaxation");
/// The model handed to the solver is malformed (non-finite data, empty bounds, bad indices).
pub const E0602_INVALID_MODEL: Code = Code::new("E0602", "the model is malformed");
/// The mission has no plan over the horizon: the model is infeasible.
pub const E0603_INFEASIBLE: Code = Code::new("E0603", "the model is infeasible");
/// The relaxation is unbounded below: some variable lacks a bound.
pub const E0604_UNBOUNDED: Code = Code::new("E0604", "the model is unbounded");
/// The interior-point solver failed numerically and nothing could be proven.
pub const E0605_NUMERICAL: Code = Code::new("E0605", "numerical trouble in the solver");
/// A node or time limit was reached before any feasible plan was found.
pub const E0606_LIMIT: Code = Code::new("E0606", "limit reached without a feasible plan");
/// Some relaxations were solved only to Clarabel's reduced accuracy (`Almost*` statuses).
pub const W0605_INACCURATE: Code = Code::new("W0605", "the solver reached only reduced accuracy");

/// The codes of this section (E0601–E0629 solving; later numbers are left to `sim`).
pub const SOLVE: &[Code] = &[
    E0601_SOLVER_SETUP,
    E0602_INVALID_MODEL,
    E0603_INFEASIBLE,
    E0604_UNBOUNDED,
    E0605_NUMERICAL,
    E0606_LIMIT,
    W0605_INACCURATE,
];

/// Every declared code, section by section.
pub fn all() -> Vec<Code> {
    let mut v = vec![E0000_BUG];
    for section in [SYNTAX, NAMES, ANALYSIS, ENCODING, TRACE, SOLVE] {
        v.extend_from_slice(section);
    }
    v
}
