//! Parsing and lowering never panic: random bytes and random mutations of the shipped specs.

use proptest::prelude::*;

const SPECS: &[&str] = &[
    include_str!("../../specs/paper.mtl"),
    include_str!("../../specs/reach_avoid.mtl"),
    include_str!("../../specs/patrol.mtl"),
    include_str!("../../specs/monitor.mtl"),
    include_str!("../fixtures/ok/explorers_unicycle.mtl"),
];

fn front(bytes: &[u8]) {
    let src = String::from_utf8_lossy(bytes);
    if let Ok(l) = mtlc::cli::front(&src) {
        let _ = mtlc::ir::print::mission(&l.mission);
    }
}

#[derive(Clone, Debug)]
enum Mutation {
    Flip(usize, u8),
    Delete(usize, usize),
    Duplicate(usize, usize, usize),
}

fn apply(src: &[u8], muts: &[Mutation]) -> Vec<u8> {
    let mut v = src.to_vec();
    for m in muts {
        if v.is_empty() {
            break;
        }
        let n = v.len();
        match *m {
            Mutation::Flip(i, b) => v[i % n] ^= b,
            Mutation::Delete(i, len) => {
                let s = i % n;
                let e = (s + len).min(n);
                v.drain(s..e);
            }
            Mutation::Duplicate(i, len, at) => {
                let s = i % n;
                let e = (s + len).min(n);
                let slice = v[s..e].to_vec();
                let at = at % (v.len() + 1);
                v.splice(at..at, slice);
            }
        }
    }
    v
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 1u8..=255).prop_map(|(i, b)| Mutation::Flip(i, b)),
        (any::<usize>(), 1usize..40).prop_map(|(i, l)| Mutation::Delete(i, l)),
        (any::<usize>(), 1usize..40, any::<usize>())
            .prop_map(|(i, l, a)| Mutation::Duplicate(i, l, a)),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn random_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        front(&bytes);
    }

    #[test]
    fn mutated_specs(which in 0..SPECS.len(), muts in proptest::collection::vec(mutation(), 1..6)) {
        front(&apply(SPECS[which].as_bytes(), &muts));
    }
}

/// Inputs at the nesting limits still parse and lower on a test thread's small stack; one more
/// level is E0108.
#[test]
fn nesting_limits() {
    let depth = mtlc::syntax::MAX_DEPTH;
    let chain = mtlc::syntax::MAX_CHAIN;
    let worst = format!(
        "signal x;\nspec s = {}{}{} x > {} {};",
        "G (".repeat(depth / 2),
        "!".repeat(chain - depth / 2 - 50),
        " x > 0 -> ".repeat(50),
        vec!["1"; chain].join(" + "),
        ")".repeat(depth / 2)
    );
    let lowered = mtlc::cli::front(&worst);
    assert!(lowered.is_ok(), "{:?}", lowered.err());
    let parens = format!(
        "signal x;\nspec s = {}x > 0{};",
        "(".repeat(depth),
        ")".repeat(depth)
    );
    assert!(mtlc::cli::front(&parens).is_ok());
    for bad in [
        format!(
            "signal x;\nspec s = {}x > 0{};",
            "(".repeat(depth + 1),
            ")".repeat(depth + 1)
        ),
        format!("signal x;\nspec s = {}(x > 0);", "!".repeat(chain + 1)),
        format!(
            "signal x;\nspec s = x > {};",
            vec!["1"; chain + 2].join("-")
        ),
    ] {
        let d = mtlc::cli::front(&bad).unwrap_err();
        assert_eq!(d.iter().next().unwrap().code.as_str(), "E0108");
    }
}
