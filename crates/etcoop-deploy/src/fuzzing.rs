//! Fuzz targets of the receive path (run by the workspace's fuzz harness and by this crate's
//! tests): any byte string must be judged without a panic, and the judgements must hold up.
//!
//! - [`datagram`]: input = one selector byte and a datagram. The selector picks the receiver
//!   (plant or controller) and its state (waiting for a peer or bound to one); the datagram goes
//!   through the whole gate: header checks, AEAD, session, replay window, payload decoder.
//!   Oracles: an accepted datagram is exactly what sealing its content gives (nothing altered
//!   gets through); an accepted datagram judged a second time by a bound gate is a replay;
//!   every verdict is counted once.
//! - [`payload`]: input = a kind byte, a dimensions byte and a plaintext payload, decoded
//!   directly (the part behind the AEAD that mutations of sealed datagrams cannot reach).
//!   Oracle: a payload that decodes is exactly the encoding of its message (canonical).
use crate::endpoint::{Counters, Gate};
use crate::frame::{Direction, Header, Kind, Reject, Sealer};
use crate::message::{examples, Dims, Message};
use std::sync::OnceLock;

/// The fuzz key.
pub const KEY: [u8; 32] = [0x5a; 32];
/// The plant's session id in the seeds.
pub const PLANT_SESSION: u64 = 0x1111_2222_3333_4444;
/// The controller's session id in the seeds.
pub const CONTROLLER_SESSION: u64 = 0x5555_6666_7777_8888;
/// Dimensions of the seeds (the paper's: two 3-joint arms).
pub const DIMS: Dims = Dims {
    nj: 6,
    k3: 6,
    spatial: false,
};
/// Sequence number the bound gates were bound at (seeds use higher ones).
const BOUND_AT: u64 = 10;

fn seal(kind_dir: Direction, m: &Message, seq: u64) -> Vec<u8> {
    let (sender, receiver) = match kind_dir {
        Direction::PlantToController => (PLANT_SESSION, CONTROLLER_SESSION),
        Direction::ControllerToPlant => (
            CONTROLLER_SESSION,
            if m.kind() == Kind::Hello {
                0
            } else {
                PLANT_SESSION
            },
        ),
    };
    let mut p = Vec::new();
    m.encode(1_700_000_000_000_000_000 + seq, &mut p);
    let mut d = Vec::new();
    Sealer::new(&KEY).seal(
        &Header {
            kind: m.kind(),
            len: 0,
            sender,
            receiver,
            seq,
        },
        &p,
        &mut d,
    );
    d
}

/// Seeds of [`datagram`]: every example message sealed for its receiver, under each state.
pub fn datagram_seeds() -> Vec<Vec<u8>> {
    static SEEDS: OnceLock<Vec<Vec<u8>>> = OnceLock::new();
    SEEDS
        .get_or_init(|| {
            let mut v = Vec::new();
            for (i, m) in examples(DIMS).iter().enumerate() {
                let dir = m.kind().direction();
                let d = seal(dir, m, BOUND_AT + 1 + i as u64);
                let to_plant = u8::from(dir == Direction::ControllerToPlant);
                for bound in [0u8, 2] {
                    let mut x = vec![to_plant | bound];
                    x.extend_from_slice(&d);
                    v.push(x);
                }
            }
            v
        })
        .clone()
}

fn gate(selector: u8) -> Gate {
    let to_plant = selector & 1 == 1;
    let (incoming, session, peer) = if to_plant {
        (
            Direction::ControllerToPlant,
            PLANT_SESSION,
            CONTROLLER_SESSION,
        )
    } else {
        (
            Direction::PlantToController,
            CONTROLLER_SESSION,
            PLANT_SESSION,
        )
    };
    let mut g = Gate::new(&KEY, incoming, session, to_plant, DIMS);
    if selector & 2 == 2 {
        g.bind_peer(peer, BOUND_AT);
    }
    g
}

/// The datagram target: `Ok(true)` when the datagram was accepted.
pub fn datagram(input: &[u8]) -> Result<bool, String> {
    let Some((&sel, d)) = input.split_first() else {
        return Ok(false);
    };
    let mut g = gate(sel);
    let mut c = Counters::default();
    let r = g.accept(d, &mut c);
    if c.datagrams_received != 1 || c.accepted + c.rejected != 1 {
        return Err(format!("verdict counted wrongly: {c:?}"));
    }
    if let Ok((h, sent, m)) = &r {
        // Only the key holder's sealing produces an accepted datagram: re-sealing what was
        // accepted gives back the same bytes (so no altered datagram got through).
        let mut p = Vec::new();
        m.encode(*sent, &mut p);
        let mut again = Vec::new();
        Sealer::new(&KEY).seal(h, &p, &mut again);
        if again != d {
            return Err("accepted a datagram its content does not seal to (a forgery)".into());
        }
        if sel & 2 == 2 && g.judge(d) != Err(Reject::Replay) {
            return Err("accepted the same datagram twice".into());
        }
    }
    Ok(r.is_ok())
}

/// Seeds of [`payload`]: every example payload with its kind and dimensions bytes.
pub fn payload_seeds() -> Vec<Vec<u8>> {
    let mut v = Vec::new();
    for m in examples(DIMS) {
        let mut p = Vec::new();
        m.encode(42, &mut p);
        let mut x = vec![m.kind().index() as u8, 1];
        x.extend_from_slice(&p);
        v.push(x);
    }
    v
}

/// The payload target: `Ok(true)` when the payload decoded.
pub fn payload(input: &[u8]) -> Result<bool, String> {
    let [k, dsel, p @ ..] = input else {
        return Ok(false);
    };
    let kind = Kind::ALL[*k as usize % Kind::ALL.len()];
    let (nj, k3, spatial) = match dsel % 4 {
        0 => (0, 0, false),
        1 => (6, 6, false),
        2 => (10, 12, true),
        _ => (48, 48, false),
    };
    let dims = Dims { nj, k3, spatial };
    let decoded = Message::decode(kind, p, dims);
    if let Ok((sent, m)) = &decoded {
        if m.kind() != kind {
            return Err(format!("decoded a {:?} as {:?}", kind, m.kind()));
        }
        // The encoding is canonical: what decodes is exactly the encoding of its message.
        let mut again = Vec::new();
        m.encode(*sent, &mut again);
        if again != p {
            return Err("the payload is not the encoding of what it decodes to".into());
        }
    }
    Ok(decoded.is_ok())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_pass_and_are_accepted() {
        for s in datagram_seeds() {
            assert_eq!(datagram(&s), Ok(true));
            let mut g = gate(s[0]);
            assert!(g.judge(&s[1..]).is_ok(), "seed {:?}", &s[..8]);
        }
        for s in payload_seeds() {
            assert_eq!(payload(&s), Ok(true));
        }
    }
}
