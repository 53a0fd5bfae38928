//! The `mtlc` command line.

fn main() {}
