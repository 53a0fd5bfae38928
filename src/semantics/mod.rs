//! Finite-trace semantics (strong/weak), robustness, progression and trace checking.
