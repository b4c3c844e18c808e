//! Fuzz targets of the receive path (run by the workspace's fuzz harness and by this crate's
//! tests): any byte string must be judged without a panic, and the judgements must hold up.
//!
//! - [`datagram`]: input = one selector byte and a datagram. The selector picks the receiver
//!   (bit 0: the plant, else the controller) and its state (bit 1: bound to a peer; bit 2, the
//!   controller unbound: its Noise handshake under way, waiting for the response; otherwise
//!   the fuzz session's keys are installed). The datagram goes through the whole gate: header
//!   checks, the Noise handshake messages, the AEAD, session, replay window, payload decoder.
//!   Oracles: an accepted transport datagram is exactly what sealing its content with the
//!   session keys gives, and an accepted handshake datagram is the fuzz handshake's own
//!   (nothing altered gets through); an accepted datagram judged a second time by a bound gate
//!   is a replay; every verdict is counted once.
//! - [`payload`]: input = a kind byte, a dimensions byte and a plaintext payload, decoded
//!   directly (the part behind the AEAD that mutations of sealed datagrams cannot reach).
//!   Oracle: a payload that decodes is exactly the encoding of its message (canonical).
//!
//! The fuzz handshake is deterministic (fixed ephemeral keys, which only tests may use), so
//! its datagrams and session keys are the same in every run.
use crate::endpoint::{Counters, Gate};
use crate::frame::{Direction, Header, Kind, Reject};
use crate::handshake::{handshake_state, read_frame, write_frame, Initiator, SessionKeys};
use crate::message::{examples, Dims, Message};
use std::sync::OnceLock;

/// The fuzz pre-shared key.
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
/// The fuzz handshake's ephemeral secrets (controller, plant).
const EPHEMERAL: [[u8; 32]; 2] = [[0x11; 32], [0x22; 32]];

/// The fuzz handshake: its two datagrams and the split() keys (controller → plant first).
pub struct FuzzSession {
    /// The controller's handshake-init.
    pub init: Vec<u8>,
    /// The plant's response.
    pub response: Vec<u8>,
    keys: ([u8; 32], [u8; 32]),
}

impl FuzzSession {
    /// The session keys.
    pub fn keys(&self) -> SessionKeys {
        SessionKeys::from_split(&self.keys.0, &self.keys.1)
    }
}

/// The controller's handshake state of the fuzz handshake, before the response.
pub fn fuzz_initiator() -> Initiator {
    Initiator::start(&KEY, CONTROLLER_SESSION, 1, None, Some(&EPHEMERAL[0]))
        .expect("the fuzz handshake's parameters are valid")
}

/// The fuzz handshake, run once.
pub fn session() -> &'static FuzzSession {
    static S: OnceLock<FuzzSession> = OnceLock::new();
    S.get_or_init(|| {
        let mut i = fuzz_initiator();
        let init = i.datagram().to_vec();
        let mut r = handshake_state(&KEY, false, None, Some(&EPHEMERAL[1]))
            .expect("the fuzz handshake's parameters are valid");
        let h = Header::decode(&init, Direction::ControllerToPlant).expect("a valid init");
        assert_eq!(read_frame(&mut r, &init, &h), Ok(true));
        let response = write_frame(
            &mut r,
            &Header {
                kind: Kind::HandshakeResponse,
                len: 0,
                sender: PLANT_SESSION,
                receiver: CONTROLLER_SESSION,
                seq: 1,
            },
        )
        .expect("the fuzz handshake answers");
        let keys = r.dangerously_get_raw_split();
        let rh = Header::decode(&response, Direction::PlantToController).expect("valid");
        let ck = i
            .finish(&response, &rh)
            .expect("authentic")
            .expect("intact");
        let mut probe = Vec::new();
        ck.to_plant.seal(
            &Header {
                kind: Kind::Ready,
                len: 0,
                sender: CONTROLLER_SESSION,
                receiver: PLANT_SESSION,
                seq: 2,
            },
            &[0; 8],
            &mut probe,
        );
        let mut plain = Vec::new();
        SessionKeys::from_split(&keys.0, &keys.1)
            .to_plant
            .open(&probe, Direction::ControllerToPlant, &mut plain)
            .expect("both sides of the fuzz handshake agree");
        FuzzSession {
            init,
            response,
            keys,
        }
    })
}

fn sessions(dir: Direction) -> (u64, u64) {
    match dir {
        Direction::PlantToController => (PLANT_SESSION, CONTROLLER_SESSION),
        Direction::ControllerToPlant => (CONTROLLER_SESSION, PLANT_SESSION),
    }
}

/// Seal `m` in the fuzz session with frame number `seq`.
fn seal(m: &Message, seq: u64) -> Vec<u8> {
    let dir = m.kind().direction();
    let (sender, receiver) = sessions(dir);
    let mut p = Vec::new();
    m.encode(1_700_000_000_000_000_000 + seq, &mut p);
    let mut d = Vec::new();
    reseal(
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

fn reseal(h: &Header, payload: &[u8], out: &mut Vec<u8>) {
    let k = session().keys();
    match h.kind.direction() {
        Direction::ControllerToPlant => k.to_plant.seal(h, payload, out),
        Direction::PlantToController => k.to_controller.seal(h, payload, out),
    }
}

/// Seeds of [`datagram`]: every example message sealed for its receiver, under each state,
/// and the two handshake datagrams.
pub fn datagram_seeds() -> Vec<Vec<u8>> {
    static SEEDS: OnceLock<Vec<Vec<u8>>> = OnceLock::new();
    SEEDS
        .get_or_init(|| {
            let mut v = Vec::new();
            for (i, m) in examples(DIMS).iter().enumerate() {
                let dir = m.kind().direction();
                let d = seal(m, BOUND_AT + 1 + i as u64);
                let to_plant = u8::from(dir == Direction::ControllerToPlant);
                for bound in [0u8, 2] {
                    let mut x = vec![to_plant | bound];
                    x.extend_from_slice(&d);
                    v.push(x);
                }
            }
            let s = session();
            for (sel, d) in [(1u8, &s.init), (4, &s.response)] {
                let mut x = vec![sel];
                x.extend_from_slice(d);
                v.push(x);
            }
            v
        })
        .clone()
}

fn gate(selector: u8) -> Gate {
    let to_plant = selector & 1 == 1;
    let bound = selector & 2 == 2;
    let (incoming, own, peer) = if to_plant {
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
    let mut g = Gate::new(&KEY, incoming, own, DIMS);
    if !to_plant && !bound && selector & 4 == 4 {
        g.set_initiator(fuzz_initiator());
        return g;
    }
    g.insert_keys(peer, session().keys());
    if bound {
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
        match m {
            Message::HandshakeInit | Message::HandshakeResponse => {
                // Only the PSK holder's handshake gets through, unaltered.
                let s = session();
                if d != s.init.as_slice() && d != s.response.as_slice() {
                    return Err(
                        "accepted a handshake datagram the fuzz handshake did not make (a forgery)"
                            .into(),
                    );
                }
            }
            _ => {
                // Only the key holder's sealing produces an accepted datagram: re-sealing
                // what was accepted gives back the same bytes (no altered datagram got
                // through).
                let mut p = Vec::new();
                m.encode(*sent, &mut p);
                let mut again = Vec::new();
                reseal(h, &p, &mut again);
                if again != d {
                    return Err(
                        "accepted a datagram its content does not seal to (a forgery)".into(),
                    );
                }
            }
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
            assert_eq!(datagram(&s), Ok(true), "seed {:?}", &s[..8]);
            let mut g = gate(s[0]);
            assert!(g.judge(&s[1..]).is_ok(), "seed {:?}", &s[..8]);
        }
        // The handshake seeds do not get through where they do not belong.
        let s = session();
        let mut bound = vec![3u8];
        bound.extend_from_slice(&s.init);
        assert_eq!(datagram(&bound), Ok(false));
        let mut done = vec![0u8];
        done.extend_from_slice(&s.response);
        assert_eq!(gate(0).judge(&s.response), Err(Reject::Auth));
        assert_eq!(datagram(&done), Ok(false));
        for s in payload_seeds() {
            assert_eq!(payload(&s), Ok(true));
        }
    }
}
