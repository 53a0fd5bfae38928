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

/// The trace CSV has no header line.
pub const E0501_EMPTY_TRACE: Code = Code::new("E0501", "the trace file is empty");
/// A column the mission reads (or `time`) is absent from the trace header.
pub const E0502_MISSING_COLUMN: Code = Code::new("E0502", "a column is missing from the trace");
/// A data row has a different number of cells than the header.
pub const E0503_RAGGED_ROW: Code = Code::new("E0503", "a trace row has the wrong number of cells");
/// A cell of a column that is read is not a number.
pub const E0504_NOT_A_NUMBER: Code = Code::new("E0504", "a trace cell is not a number");
/// A cell of a column that is read is NaN or infinite.
pub const E0505_NON_FINITE: Code = Code::new("E0505", "a trace cell is not finite");
/// The `time` column is not strictly increasing.
pub const E0506_TIME_NOT_INCREASING: Code =
    Code::new("E0506", "trace time is not strictly increasing");
/// Two header cells have the same name.
pub const E0507_DUPLICATE_COLUMN: Code = Code::new("E0507", "a trace column appears twice");
/// `check --trace --spec NAME` names no spec of the mission.
pub const E0508_UNKNOWN_SPEC: Code = Code::new("E0508", "no spec has the requested name");

/// The codes of this section.
pub const TRACE: &[Code] = &[
    E0501_EMPTY_TRACE,
    E0502_MISSING_COLUMN,
    E0503_RAGGED_ROW,
    E0504_NOT_A_NUMBER,
    E0505_NON_FINITE,
    E0506_TIME_NOT_INCREASING,
    E0507_DUPLICATE_COLUMN,
    E0508_UNKNOWN_SPEC,
];

// ---- E06xx: solving and simulation (owned by `solve`, `sim`) ----

/// The codes of this section.
pub const SOLVE: &[Code] = &[];

/// Every declared code, section by section.
pub fn all() -> Vec<Code> {
    let mut v = vec![E0000_BUG];
    for section in [SYNTAX, NAMES, ANALYSIS, ENCODING, TRACE, SOLVE] {
        v.extend_from_slice(section);
    }
    v
}
