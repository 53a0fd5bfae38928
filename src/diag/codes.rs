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

/// The mission declares no relay agent.
pub const E0401_NO_RELAY: Code = Code::new("E0401", "no relay agent to plan for");
/// Neither the options nor the mission give a horizon N.
pub const E0402_NO_HORIZON: Code = Code::new("E0402", "no planning horizon");
/// An atom reads a signal the plan cannot predict (plain signals, true explorer positions).
pub const E0403_UNPLANNABLE: Code = Code::new("E0403", "atom cannot be planned");
/// A big-M needs a bound that is infinite (no input or state bounds).
pub const E0404_UNBOUNDED: Code = Code::new("E0404", "big-M needs a finite output bound");
/// The history already violates the spec.
pub const E0405_VIOLATED: Code = Code::new("E0405", "spec already violated by the history");
/// An input of the encoder has the wrong shape.
pub const E0406_SHAPE: Code = Code::new("E0406", "encoder input of the wrong shape");
/// A polyhedral distance approximation with fewer than 3 facets.
pub const E0407_FACETS: Code = Code::new("E0407", "too few facets for a polyhedral distance");

/// The codes of this section.
pub const ENCODING: &[Code] = &[
    E0401_NO_RELAY,
    E0402_NO_HORIZON,
    E0403_UNPLANNABLE,
    E0404_UNBOUNDED,
    E0405_VIOLATED,
    E0406_SHAPE,
    E0407_FACETS,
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
