//! Parse, lower and analyse a mission from the library, then print what the theory says about
//! each explorer: the Riccati solution's eigenvalues and the dwell-time bound nᵢ.
//!
//! `cargo run --example check_spec -- specs/paper.mtl`

use mtlc::ir::ExplorerId;

fn main() -> Result<(), String> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "specs/paper.mtl".to_owned());
    let src = std::fs::read_to_string(&path).map_err(|e| format!("cannot read `{path}`: {e}"))?;
    let analysed = mtlc::compile(&src).map_err(|d| {
        d.iter()
            .map(|x| format!("{}: {}", x.code, x.message))
            .collect::<Vec<_>>()
            .join("\n")
    })?;
    for (i, e) in analysed.mission.explorers.iter().enumerate() {
        let id = ExplorerId::from_index(i);
        let n = analysed.report.dwell_steps(id);
        let p = analysed
            .explorer_model(id)
            .map(|m| m.p.symmetric_eigenvalues());
        println!(
            "explorer `{}`: n = {}, eigenvalues of P = {}",
            e.name.value,
            n.map_or_else(|| "-".to_owned(), |n| n.to_string()),
            p.map_or_else(
                || "-".to_owned(),
                |v| v
                    .iter()
                    .map(|x| format!("{x:.4}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        );
    }
    Ok(())
}
