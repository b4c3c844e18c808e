//! The deployment's payload decoder alone (the part behind the AEAD, which mutated sealed
//! datagrams cannot reach): every kind, four session sizes (planar and spatial).
//!
//! Input: a kind byte (index into the kinds, modulo), a dimensions byte, the plaintext payload.
//! Oracle (`etcoop_deploy::fuzzing::payload`): no panic; a payload that decodes is exactly the
//! encoding of its message (the encoding is canonical).
use crate::{Outcome, Target};

/// The target.
pub const TARGET: Target = Target {
    name: "udp_payload",
    seeds: etcoop_deploy::fuzzing::payload_seeds,
    dictionary: &[
        "\u{0}\u{0}\u{0}\u{0}\u{0}\u{0}\u{0}\u{0}",
        "\u{7f}\u{7f}\u{7f}\u{7f}\u{7f}\u{7f}\u{7f}\u{7f}",
        "\u{1}",
        "\u{2}",
        "\u{0}\u{4}",
        "{\"a\":1}",
    ],
    run,
};

fn run(input: &[u8]) -> Result<Outcome, String> {
    Ok(if etcoop_deploy::fuzzing::payload(input)? {
        Outcome::Accepted
    } else {
        Outcome::Rejected
    })
}
