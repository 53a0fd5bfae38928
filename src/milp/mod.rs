//! A solver-neutral mixed-integer model (linear rows, second-order cones, linear or convex
//! quadratic objective) and its writers.
//!
//! Consumes: variables and rows built by the encoder ([`encode`]) or by hand. Produces: a
//! [`Model`] that the built-in branch-and-bound ([`crate::solve`]) or an external solver takes,
//! and its text ([`print`]), CPLEX LP ([`lp`]), free MPS ([`mps`]) and JSON ([`json`]) forms.

pub mod encode;
pub mod json;
pub mod lp;
pub mod model;
pub mod mps;
pub mod print;

pub use model::*;
