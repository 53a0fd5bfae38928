//! Parses and lowers arbitrary input: the front end must never panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let src = String::from_utf8_lossy(data);
    if let Ok(lowered) = mtlc::cli::front(&src) {
        let _ = mtlc::ir::print::mission(&lowered.mission);
    }
});
