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

/// A simulation parameter is out of range (E0650–E0699 belong to `sim`).
pub const E0650_SIM_INVALID_PARAMETER: Code =
    Code::new("E0650", "a simulation parameter is out of range");
/// The simulation's matrices, states or axes do not agree in size.
pub const E0651_SIM_SHAPE_MISMATCH: Code = Code::new(
    "E0651",
    "simulation matrices, states or axes disagree in size",
);
/// A unicycle explorer's model is not a planar double integrator.
pub const E0652_SIM_UNICYCLE_SHAPE: Code = Code::new(
    "E0652",
    "a unicycle explorer needs a planar double-integrator model",
);
/// The planner failed at a step of the closed loop.
pub const E0653_SIM_PLANNER_FAILED: Code =
    Code::new("E0653", "the relay planner failed during the closed loop");
/// The planner returned a plan of the wrong length, width or with non-finite inputs.
pub const E0654_SIM_PLAN_MALFORMED: Code =
    Code::new("E0654", "the relay planner returned a malformed plan");
/// A simulated state became non-finite.
pub const E0655_SIM_DIVERGED: Code = Code::new("E0655", "a simulated state became non-finite");
/// Writing a simulation result file failed.
pub const E0656_SIM_WRITE_FAILED: Code =
    Code::new("E0656", "writing a simulation result file failed");

/// The codes of this section.
pub const SOLVE: &[Code] = &[
    E0650_SIM_INVALID_PARAMETER,
    E0651_SIM_SHAPE_MISMATCH,
    E0652_SIM_UNICYCLE_SHAPE,
    E0653_SIM_PLANNER_FAILED,
    E0654_SIM_PLAN_MALFORMED,
    E0655_SIM_DIVERGED,
    E0656_SIM_WRITE_FAILED,
];

/// Every declared code, section by section.
pub fn all() -> Vec<Code> {
    let mut v = vec![E0000_BUG];
    for section in [SYNTAX, NAMES, ANALYSIS, ENCODING, TRACE, SOLVE] {
        v.extend_from_slice(section);
    }
    v
}
