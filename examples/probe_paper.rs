use mtlc::analysis::analyse;
use mtlc::ir::{ExplorerId, SpecId};
use mtlc::milp::encode::{
    DistanceEncoding, EncodeInput, EncodeOptions, Norm, ObjectiveKind, encode,
};
use nalgebra::DVector;
use std::time::{Duration, Instant};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let spec_name = args.get(1).cloned().unwrap_or("s1_phi1".into());
    let n: u32 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(20);
    let src =
        std::fs::read_to_string(std::env::var("SPEC").unwrap_or("specs/paper.mtl".into())).unwrap();
    let lowered = mtlc::cli::front(&src).map_err(|_| ()).unwrap();
    let a = analyse(lowered.mission).map_err(|_| ()).unwrap();
    let m = &a.mission;
    let spec = SpecId::from_index(
        m.specs
            .iter()
            .position(|s| s.name.value == spec_name)
            .unwrap(),
    );
    let (ad, bd) = a.report.relay_discrete().unwrap();
    let relay = m.relay.as_ref().unwrap();
    let xg = m.goal.as_ref().unwrap().value.clone();
    let mut est = Vec::new();
    for (i, e) in m.explorers.iter().enumerate() {
        let em = a.explorer_model(ExplorerId::from_index(i)).unwrap();
        let c = &m.model_of(e).c;
        let mut xh = e.x0.clone();
        let mut v = Vec::new();
        for _ in 0..=n {
            v.push(c * &xh);
            xh = em.next_estimate(&xg, &xh).unwrap();
        }
        est.push(v);
    }
    // history: atom truth at index 0
    let samples_truth: Vec<Vec<bool>> = m
        .formulas
        .atoms()
        .iter()
        .map(|at| {
            // crude: evaluate with semantics atoms on one-sample
            let mut s = mtlc::semantics::atoms::Samples::new(1);
            for sig in mtlc::semantics::atoms::signals_of(&at.kind, &m.regions) {
                let val = match sig {
                    mtlc::ir::SignalRef::Relay(k) => (&relay.model.c * &relay.x0)[k],
                    mtlc::ir::SignalRef::Est(e, k) => est[e.index()][0][k],
                    mtlc::ir::SignalRef::True(e, k) => est[e.index()][0][k],
                    mtlc::ir::SignalRef::Plain(_) => 0.0,
                };
                let _ = s.insert(sig, vec![val]);
            }
            mtlc::semantics::atoms::truth(&at.kind, &m.regions, &s).unwrap()
        })
        .collect();
    let x0: DVector<f64> = relay.x0.clone();
    let input = EncodeInput {
        mission: m,
        spec,
        a_d: ad,
        b_d: bd,
        step: 0,
        horizon: Some(n),
        x0: &x0,
        history: &samples_truth,
        estimates: &est,
    };
    let opts = EncodeOptions {
        objective: ObjectiveKind::InputNorm(Norm::L1),
        distance: DistanceEncoding::Polyhedral(16),
        encoding: mtlc::milp::encode::Encoding::Standard,
    };
    let t = Instant::now();
    let enc = match encode(&input, &opts) {
        Ok(e) => e,
        Err(d) => {
            for x in d.iter() {
                println!("{} {}", x.code, x.message);
            }
            return;
        }
    };
    println!("encode {:?} {:?}", t.elapsed(), enc.stats);
    if let Ok(path) = std::env::var("MPS") {
        std::fs::write(
            &path,
            mtlc::milp::mps::to_mps(&enc.model, "paper")
                .map_err(|d| d.message)
                .unwrap(),
        )
        .unwrap();
    }
    let mut st = mtlc::solve::Settings::default();
    st.time_limit = Some(Duration::from_secs(
        args.get(3).and_then(|s| s.parse().ok()).unwrap_or(60),
    ));
    let t = Instant::now();
    let out = mtlc::solve::solve(&enc.model, &st, None);
    println!("solve {:?}: {}", t.elapsed(), out);
}
