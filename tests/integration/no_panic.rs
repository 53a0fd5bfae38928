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
