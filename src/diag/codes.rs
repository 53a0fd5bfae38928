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

// E0450–E0469: model validation, writers and the HiGHS backend (owned by `milp` model/writers
// and `highs`).

/// A variable, row or cone name is not valid in LP/MPS files.
pub const E0450_INVALID_NAME: Code = Code::new("E0450", "invalid variable, row or cone name");
/// Two variables, or two rows/cones, share a name.
pub const E0451_DUPLICATE_NAME: Code = Code::new("E0451", "duplicate name in the model");
/// A variable's bounds are NaN, empty (lo > hi) or infinite on the wrong side.
pub const E0452_INVALID_BOUNDS: Code = Code::new("E0452", "invalid variable bounds");
/// A binary variable's bounds are not 0 or 1.
pub const E0453_BINARY_BOUNDS: Code =
    Code::new("E0453", "binary variable with bounds other than 0 or 1");
/// A coefficient, constant or right-hand side is NaN or infinite.
pub const E0454_NON_FINITE: Code = Code::new("E0454", "non-finite coefficient in the model");
/// An expression refers to a variable that does not exist.
pub const E0455_UNKNOWN_VAR: Code = Code::new("E0455", "variable id out of range");
/// Quadratic objective terms are not sorted pairs (i, j) with i <= j, each once.
pub const E0456_BAD_QUADRATIC: Code = Code::new("E0456", "malformed quadratic objective");
/// The LP/MPS writers cannot carry second-order cones.
pub const E0457_CONES_UNSUPPORTED: Code = Code::new(
    "E0457",
    "second-order cones cannot be written in this format",
);
/// A row without variables cannot be written in LP format when the model has no variable.
pub const E0458_EMPTY_ROW: Code = Code::new("E0458", "constant row in a model without variables");
/// The HiGHS backend takes linear models only.
pub const E0460_HIGHS_NOT_LINEAR: Code = Code::new(
    "E0460",
    "model with cones or quadratic terms given to HiGHS",
);
/// HiGHS rejected the model, an option or failed while solving.
pub const E0461_HIGHS_FAILED: Code = Code::new("E0461", "HiGHS reported an error");
/// HiGHS could not read an LP or MPS file.
pub const E0462_HIGHS_READ: Code = Code::new("E0462", "HiGHS could not read a model file");

/// The codes of this section.
pub const ENCODING: &[Code] = &[
    E0450_INVALID_NAME,
    E0451_DUPLICATE_NAME,
    E0452_INVALID_BOUNDS,
    E0453_BINARY_BOUNDS,
    E0454_NON_FINITE,
    E0455_UNKNOWN_VAR,
    E0456_BAD_QUADRATIC,
    E0457_CONES_UNSUPPORTED,
    E0458_EMPTY_ROW,
    E0460_HIGHS_NOT_LINEAR,
    E0461_HIGHS_FAILED,
    E0462_HIGHS_READ,
];

// ---- E05xx: traces (owned by `semantics::trace`) ----

/// The codes of this section.
pub const TRACE: &[Code] = &[];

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
