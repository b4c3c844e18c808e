//! The deployment's receive path (crate `etcoop-deploy`, docs/deploy.md): header checks, the
//! Noise handshake messages, XChaCha20-Poly1305 under the session keys, session, replay window
//! and payload decoder, as one gate.
//!
//! Input: a selector byte (bit 0: the plant receives, else the controller; bit 1: a peer is
//! bound; bit 2, the controller unbound: its handshake is under way) and a datagram. Oracle
//! (`etcoop_deploy::fuzzing::datagram`): no panic; an accepted transport datagram is exactly
//! what sealing its content with the fuzz session's keys gives, and an accepted handshake
//! datagram is the fuzz handshake's own (nothing altered gets through); a bound gate refuses
//! an accepted datagram the second time; each verdict is counted once.
use crate::{Outcome, Target};

/// The target.
pub const TARGET: Target = Target {
    name: "udp_datagram",
    seeds: etcoop_deploy::fuzzing::datagram_seeds,
    dictionary: &[
        "EC\u{2}",
        "EC\u{2}\u{11}\u{2}\u{0}",
        "EC\u{2}\u{10}\u{1}\u{0}",
        "EC\u{2}\u{5}\u{2}\u{0}\u{40}\u{0}",
        "EC\u{2}\u{6}\u{1}\u{0}\u{40}\u{0}",
        "EC\u{1}",
        "\u{0}\u{0}\u{0}\u{0}\u{0}\u{0}\u{0}\u{0}",
        "\u{7f}\u{7f}",
        "\u{0}\u{20}",
    ],
    run,
};

fn run(input: &[u8]) -> Result<Outcome, String> {
    Ok(if etcoop_deploy::fuzzing::datagram(input)? {
        Outcome::Accepted
    } else {
        Outcome::Rejected
    })
}
