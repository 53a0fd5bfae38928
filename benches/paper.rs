//! The paper's six specs (`specs/paper.mtl`, s1_phi1..s2_phi3) at ℓ = 0, N = 20: the built-in
//! branch-and-bound against HiGHS on the same model, 1-norm objective with the polyhedral
//! distance (16 facets), and the built-in solver alone on the 2-norm objective with cones.
//!
//! Run with `cargo bench --features highs --bench paper` (without the feature the HiGHS
//! columns are empty). `PAPER_SPECS=s1_phi1,s2_phi1` restricts the specs, `PAPER_LIMIT=30`
//! sets the time limit per solve in seconds (default 60), `PAPER_CONE=0` skips the cone rows.
//! Prints a markdown table.

use std::time::Duration;

use mtlc::analysis::analyse;
use mtlc::ir::{ExplorerId, SignalRef, SpecId};
use mtlc::milp::Model;
use mtlc::milp::encode::{
    DistanceEncoding, EncodeInput, EncodeOptions, Encoding, Norm, Objective, PLAN_MARGIN, encode,
};
use mtlc::semantics::atoms::{Samples, signals_of, truth};
use mtlc::solve::{Outcome, Settings, Status, solve};
use nalgebra::DVector;

const SPECS: [&str; 6] = [
    "s1_phi1", "s1_phi2", "s1_phi3", "s2_phi1", "s2_phi2", "s2_phi3",
];
const HORIZON: u32 = 20;

/// Encodes `spec` of the paper mission at ℓ = 0 with horizon N.
fn build(src: &str, spec_name: &str, n: u32, opts: &EncodeOptions) -> Result<Model, String> {
    let lowered = mtlc::cli::front(src).map_err(|d| format!("front end: {d:?}"))?;
    let a = analyse(lowered.mission).map_err(|d| format!("analysis: {d:?}"))?;
    let m = &a.mission;
    let spec = m
        .specs
        .iter()
        .position(|s| s.name.value == spec_name)
        .map(SpecId::from_index)
        .ok_or_else(|| format!("no spec `{spec_name}`"))?;
    let (a_d, b_d) = a.report.relay_discrete().ok_or("no relay model")?;
    let relay = m.relay.as_ref().ok_or("no relay")?;
    let goal = &m.goal.as_ref().ok_or("no goal")?.value;
    let mut estimates = Vec::new();
    for (i, e) in m.explorers.iter().enumerate() {
        let em = a
            .explorer_model(ExplorerId::from_index(i))
            .ok_or("no explorer model")?;
        let c = &m.model_of(e).c;
        let mut x_hat = e.x0.clone();
        let mut ys = Vec::new();
        for _ in 0..=n {
            ys.push(c * &x_hat);
            x_hat = em
                .next_estimate(goal, &x_hat)
                .ok_or("estimate prediction failed")?;
        }
        estimates.push(ys);
    }
    let y_relay = &relay.model.c * &relay.x0;
    let mut history = Vec::new();
    for atom in m.formulas.atoms() {
        let mut s = Samples::new(1);
        for sig in signals_of(&atom.kind, &m.regions) {
            let v = match sig {
                SignalRef::Relay(k) => y_relay[k],
                SignalRef::Est(e, k) | SignalRef::True(e, k) => estimates[e.index()][0][k],
                SignalRef::Plain(_) => 0.0,
            };
            s.insert(sig, vec![v]).map_err(|d| d.message)?;
        }
        history.push(truth(&atom.kind, &m.regions, &s).map_err(|d| d.message)?);
    }
    let x0: DVector<f64> = relay.x0.clone();
    let input = EncodeInput {
        mission: m,
        spec,
        a_d,
        b_d,
        step: 0,
        horizon: Some(n),
        x0: &x0,
        history: &history,
        history_rho: &[],
        estimates: &estimates,
    };
    let enc = encode(&input, opts).map_err(|d| format!("encode: {d:?}"))?;
    Ok(enc.model)
}

fn secs(d: Option<Duration>) -> String {
    d.map_or_else(|| "-".to_string(), |d| format!("{:.2}", d.as_secs_f64()))
}

/// Status, nodes, first incumbent, 1 % gap time, optimal time, objective, gap of the built-in
/// solver (the 1 % time from a separate run with `rel_gap = 1e-2`).
fn builtin(model: &Model, limit: Duration) -> [String; 7] {
    let base = Settings {
        time_limit: Some(limit),
        ..Settings::default()
    };
    let one: Outcome = solve(
        model,
        &Settings {
            rel_gap: 1e-2,
            ..base.clone()
        },
        None,
    );
    let full = solve(model, &base, None);
    let reached_one = matches!(one.status, Status::Optimal);
    [
        full.status.to_string(),
        full.nodes.to_string(),
        secs(full.time_to_first_incumbent),
        if reached_one {
            secs(Some(one.time))
        } else {
            "-".into()
        },
        if full.status == Status::Optimal {
            secs(Some(full.time))
        } else {
            "-".into()
        },
        if full.x.is_some() {
            format!("{:.2}", full.objective)
        } else {
            "-".into()
        },
        if full.x.is_some() {
            format!("{:.1} %", 100.0 * full.gap)
        } else {
            "-".into()
        },
    ]
}

/// Status, 1 % gap time, time, objective and gap of HiGHS on the same model.
#[cfg(feature = "highs")]
fn highs(model: &Model, limit: Duration) -> [String; 5] {
    use mtlc::highs::{HighsOptions, HighsStatus, solve as highs_solve};
    let base = HighsOptions {
        time_limit: Some(limit.as_secs_f64()),
        ..HighsOptions::default()
    };
    let one = highs_solve(
        model,
        &HighsOptions {
            mip_rel_gap: Some(1e-2),
            ..base.clone()
        },
    );
    let full = highs_solve(model, &base);
    match (one, full) {
        (Ok(one), Ok(full)) => [
            format!("{:?}", full.status),
            if one.status == HighsStatus::Optimal {
                secs(Some(one.time))
            } else {
                "-".into()
            },
            if full.status == HighsStatus::Optimal {
                secs(Some(full.time))
            } else {
                "-".into()
            },
            full.objective.map_or("-".into(), |o| format!("{o:.2}")),
            full.gap
                .map_or("-".into(), |g| format!("{:.1} %", 100.0 * g)),
        ],
        (Err(d), _) | (_, Err(d)) => [
            format!("error: {}", d.message),
            "-".into(),
            "-".into(),
            "-".into(),
            "-".into(),
        ],
    }
}

#[cfg(not(feature = "highs"))]
fn highs(_: &Model, _: Duration) -> [String; 5] {
    [
        "not built".into(),
        "-".into(),
        "-".into(),
        "-".into(),
        "-".into(),
    ]
}

fn main() -> Result<(), String> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/specs/paper.mtl");
    let src = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let limit = Duration::from_secs(
        std::env::var("PAPER_LIMIT")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(60),
    );
    let chosen: Vec<String> = std::env::var("PAPER_SPECS").map_or_else(
        |_| SPECS.iter().map(|s| (*s).to_string()).collect(),
        |s| s.split(',').map(str::to_string).collect(),
    );
    let cones = std::env::var("PAPER_CONE").map_or(true, |v| v != "0");
    println!(
        "time limit {} s per solve; N = {HORIZON}, l = 0",
        limit.as_secs()
    );
    println!(
        "| spec | objective / distance | bins | rows | cones | built-in status | nodes | first inc. (s) | 1 % gap (s) | optimal (s) | objective | gap | HiGHS status | HiGHS 1 % (s) | HiGHS optimal (s) | HiGHS objective | HiGHS gap |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for spec in &chosen {
        let mut variants = vec![(
            "1-norm / polyhedral 16",
            EncodeOptions {
                objective: Some(Objective::effort(Norm::L1)),
                distance: DistanceEncoding::Polyhedral(16),
                encoding: Encoding::Standard,
                margin: PLAN_MARGIN,
            },
        )];
        if cones {
            variants.push((
                "2-norm / cone",
                EncodeOptions {
                    objective: Some(Objective::effort(Norm::L2)),
                    distance: DistanceEncoding::Cone,
                    encoding: Encoding::Standard,
                    margin: PLAN_MARGIN,
                },
            ));
        }
        for (name, opts) in variants {
            let model = build(&src, spec, HORIZON, &opts)?;
            let b = builtin(&model, limit);
            let h = if model.is_linear() {
                highs(&model, limit)
            } else {
                [
                    "n/a (cones)".into(),
                    "-".into(),
                    "-".into(),
                    "-".into(),
                    "-".into(),
                ]
            };
            println!(
                "| {spec} | {name} | {} | {} | {} | {} | {} |",
                model.n_binaries(),
                model.rows.len(),
                model.cones.len(),
                b.join(" | "),
                h.join(" | ")
            );
        }
    }
    Ok(())
}
