//! `mtlc check FILE` on arbitrary bytes as the mission.
//! The contract (no panic, no internal error, invalid input explained by a coded diagnostic)
//! is checked by `tests/integration/entry_points.rs`, shared with the normal test suite.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "../../tests/integration/entry_points.rs"]
#[allow(dead_code, reason = "each target calls one of the entry points")]
mod entry_points;

fuzz_target!(|data: &[u8]| {
    entry_points::check(data);
});
