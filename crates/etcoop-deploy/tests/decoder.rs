//! The frame decoder never panics: both fuzz targets of [`etcoop_deploy::fuzzing`] on arbitrary
//! bytes and on mutated seeds (bit flips, byte changes, truncations, insertions, splices), with
//! their oracles (no forgery accepted, no datagram accepted twice, decoding is a fixpoint).
//! The long runs go through the workspace's fuzz harness (docs/deploy.md).
use etcoop_deploy::fuzzing::{datagram, datagram_seeds, payload, payload_seeds};
use proptest::prelude::*;

#[derive(Clone, Debug)]
enum Op {
    Flip(usize, u8),
    Set(usize, u8),
    Truncate(usize),
    Insert(usize, Vec<u8>),
    Splice(usize, usize, usize),
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        3 => (any::<usize>(), 1u8..).prop_map(|(p, b)| Op::Flip(p, b)),
        2 => (any::<usize>(), any::<u8>()).prop_map(|(p, b)| Op::Set(p, b)),
        1 => any::<usize>().prop_map(Op::Truncate),
        1 => (any::<usize>(), proptest::collection::vec(any::<u8>(), 1..16)).prop_map(|(p, b)| Op::Insert(p, b)),
        1 => (any::<usize>(), any::<usize>(), any::<usize>()).prop_map(|(p, k, q)| Op::Splice(p, k, q)),
    ]
}

fn mutate(seed: &[u8], ops: &[Op], seeds: &[Vec<u8>]) -> Vec<u8> {
    let mut v = seed.to_vec();
    for o in ops {
        let n = v.len();
        match o {
            Op::Flip(p, b) if n > 0 => v[p % n] ^= b,
            Op::Set(p, b) if n > 0 => v[p % n] = *b,
            Op::Truncate(p) => v.truncate(p % (n + 1)),
            Op::Insert(p, b) => {
                let at = p % (n + 1);
                v.splice(at..at, b.iter().copied());
            }
            Op::Splice(p, k, q) => {
                let other = &seeds[k % seeds.len()];
                v.truncate(p % (n + 1));
                v.extend_from_slice(&other[q % (other.len() + 1)..]);
            }
            _ => {}
        }
    }
    v
}

fn input(seeds: Vec<Vec<u8>>) -> impl Strategy<Value = Vec<u8>> {
    let n = seeds.len();
    let s2 = seeds.clone();
    prop_oneof![
        6 => (0..n, proptest::collection::vec(op(), 0..6))
            .prop_map(move |(i, ops)| mutate(&s2[i], &ops, &s2)),
        1 => proptest::collection::vec(any::<u8>(), 0..600),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 20_000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn datagram_target_holds(d in input(datagram_seeds())) {
        prop_assert!(datagram(&d).is_ok(), "{:?}", datagram(&d));
    }

    #[test]
    fn payload_target_holds(p in input(payload_seeds())) {
        prop_assert!(payload(&p).is_ok(), "{:?}", payload(&p));
    }
}

#[test]
fn every_seed_holds() {
    for s in datagram_seeds() {
        assert_eq!(datagram(&s), Ok(true));
    }
    for s in payload_seeds() {
        assert_eq!(payload(&s), Ok(true));
    }
}
