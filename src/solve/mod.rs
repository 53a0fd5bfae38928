//! Branch-and-bound over Clarabel relaxations.
