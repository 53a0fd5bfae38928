//! Plan a spec open loop at ℓ = 0 with a short horizon and print the report.
//!
//! `cargo run --example plan_once -- specs/reach_avoid.mtl`

use mtlc::ir::SpecId;
use mtlc::synth::{SynthOptions, plan_once};

fn main() -> Result<(), String> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "specs/patrol.mtl".to_owned());
    let src = std::fs::read_to_string(&path).map_err(|e| format!("cannot read `{path}`: {e}"))?;
    let messages = |d: mtlc::diag::Diagnostics| {
        d.iter()
            .map(|x| format!("{}: {}", x.code, x.message))
            .collect::<Vec<_>>()
            .join("\n")
    };
    let analysed = mtlc::compile(&src).map_err(messages)?;
    let opts = SynthOptions {
        horizon: Some(6),
        ..SynthOptions::default()
    };
    let report = plan_once(&analysed, SpecId::from_index(0), &opts).map_err(messages)?;
    print!("{}", report.render_text());
    Ok(())
}
