//! The datagram: a 32-byte versioned header (sent in clear, authenticated as associated data),
//! the payload encrypted with XChaCha20-Poly1305 under the session's key for its direction
//! (from the Noise handshake, [`crate::handshake`]), and the 16-byte Poly1305 tag. The two
//! handshake frames carry a Noise message instead (same layout: header, 64 bytes, 16-byte tag).
//!
//! ```text
//! offset size field
//!  0     2    magic "EC" (0x45 0x43)
//!  2     1    version (2)
//!  3     1    kind (Kind)
//!  4     1    direction: 1 = plant → controller, 2 = controller → plant
//!  5     1    flags (0; anything else is rejected)
//!  6     2    L = payload length in bytes (u16, little-endian), at most MAX_PAYLOAD
//!  8     8    sender session id (u64 LE, random per process, never 0)
//! 16     8    receiver session id (u64 LE; 0 in a handshake-init, which does not know it yet)
//! 24     8    sequence number (u64 LE, per datagram and direction, from 1)
//! 32     L    ciphertext
//! 32+L  16    tag
//! ```
//!
//! Nonce: the header's bytes 8..32 (sender session ‖ receiver session ‖ sequence number), 24
//! bytes, the XChaCha20 nonce size. Associated data: the header's bytes 0..32. A datagram is
//! exactly `32 + L + 16` bytes. The full specification, the replay window and the threat model
//! are in docs/deploy.md.
use chacha20poly1305::aead::{AeadInOut, KeyInit};
use chacha20poly1305::{Tag, XChaCha20Poly1305, XNonce};
use serde::Serialize;

/// Magic bytes at offset 0.
pub const MAGIC: [u8; 2] = *b"EC";
/// Frame format version.
pub const VERSION: u8 = 2;
/// Header bytes.
pub const HEADER_LEN: usize = 32;
/// Poly1305 tag bytes.
pub const TAG_LEN: usize = 16;
/// Header plus tag.
pub const OVERHEAD: usize = HEADER_LEN + TAG_LEN;
/// Largest payload (plaintext) in bytes.
pub const MAX_PAYLOAD: usize = 8192;
/// Largest datagram in bytes.
pub const MAX_DATAGRAM: usize = OVERHEAD + MAX_PAYLOAD;

/// Which way a datagram travels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Direction {
    /// Plant (sensors, actuator) → controller.
    PlantToController = 1,
    /// Controller → plant.
    ControllerToPlant = 2,
}

impl Direction {
    fn from_u8(b: u8) -> Option<Self> {
        match b {
            1 => Some(Direction::PlantToController),
            2 => Some(Direction::ControllerToPlant),
            _ => None,
        }
    }
}

/// Datagram kinds. Each has one direction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kind {
    /// Controller asks to join (scenario fingerprint, mode, dimensions, names).
    Hello = 0x01,
    /// The controller's Noise handshake message (`psk, e`).
    HandshakeInit = 0x05,
    /// The plant's Noise handshake message (`e, ee`).
    HandshakeResponse = 0x06,
    /// Plant accepts a Hello (carries the plant's session id in the header).
    Welcome = 0x02,
    /// Plant refuses a Hello (reason text).
    Refuse = 0x03,
    /// Controller confirms the session (first frame bound to both session ids).
    Ready = 0x04,
    /// A sensor sample for the controller.
    Sensor = 0x10,
    /// A torque command (the trigger sent).
    Torque = 0x11,
    /// "Hold": the controller's answer when the trigger sends nothing (lockstep).
    Hold = 0x12,
    /// The controller failed (its error ends the run like a divergence).
    Fault = 0x13,
    /// Liveness from a controller that has sent nothing for a while (real time).
    Heartbeat = 0x14,
    /// The run is over (status).
    End = 0x20,
    /// The controller's report, in answer to End.
    Bye = 0x21,
    /// Plant acknowledges Bye.
    ByeAck = 0x22,
    /// The controller stops (Ctrl-C) before the end.
    Abort = 0x23,
}

impl Kind {
    /// Every kind, in code order.
    pub const ALL: [Kind; 15] = [
        Kind::Hello,
        Kind::Welcome,
        Kind::Refuse,
        Kind::Ready,
        Kind::HandshakeInit,
        Kind::HandshakeResponse,
        Kind::Sensor,
        Kind::Torque,
        Kind::Hold,
        Kind::Fault,
        Kind::Heartbeat,
        Kind::End,
        Kind::Bye,
        Kind::ByeAck,
        Kind::Abort,
    ];

    /// The kind with this code.
    pub fn from_u8(b: u8) -> Option<Self> {
        Kind::ALL.iter().copied().find(|k| *k as u8 == b)
    }

    /// The direction frames of this kind travel.
    pub fn direction(self) -> Direction {
        match self {
            Kind::Welcome
            | Kind::Refuse
            | Kind::HandshakeResponse
            | Kind::Sensor
            | Kind::End
            | Kind::ByeAck => Direction::PlantToController,
            _ => Direction::ControllerToPlant,
        }
    }

    /// Lower-case name (counters, docs).
    pub fn name(self) -> &'static str {
        match self {
            Kind::Hello => "hello",
            Kind::Welcome => "welcome",
            Kind::Refuse => "refuse",
            Kind::Ready => "ready",
            Kind::HandshakeInit => "handshake-init",
            Kind::HandshakeResponse => "handshake-response",
            Kind::Sensor => "sensor",
            Kind::Torque => "torque",
            Kind::Hold => "hold",
            Kind::Fault => "fault",
            Kind::Heartbeat => "heartbeat",
            Kind::End => "end",
            Kind::Bye => "bye",
            Kind::ByeAck => "bye-ack",
            Kind::Abort => "abort",
        }
    }

    /// Index in [`Kind::ALL`].
    pub fn index(self) -> usize {
        Kind::ALL.iter().position(|k| *k == self).unwrap_or(0)
    }
}

/// The decoded header.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Header {
    /// Kind.
    pub kind: Kind,
    /// Payload length (plaintext bytes).
    pub len: u16,
    /// Sender's session id.
    pub sender: u64,
    /// Receiver's session id (0: unknown yet, only in a handshake-init).
    pub receiver: u64,
    /// Sequence number of this datagram in its direction.
    pub seq: u64,
}

/// Why a datagram was dropped. Each class has a counter (`rejected_<class>`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reject {
    /// Shorter than a header and a tag, or shorter than its header's length field says.
    Truncated,
    /// Bad magic, version, kind, flags, a length field above the maximum or shorter than the
    /// datagram.
    Header,
    /// A kind or direction byte this receiver never accepts (e.g. its own frames reflected).
    Direction,
    /// The tag does not verify: forged, or altered in transit (any bit of header, ciphertext
    /// or tag).
    Auth,
    /// Authentic, but its sequence number was seen already or is older than the window.
    Replay,
    /// Authentic, but for another session (an old run, another peer).
    Session,
    /// Authentic and fresh, but the payload does not decode (wrong size for the session).
    Payload,
}

impl Reject {
    /// Every class.
    pub const ALL: [Reject; 7] = [
        Reject::Truncated,
        Reject::Header,
        Reject::Direction,
        Reject::Auth,
        Reject::Replay,
        Reject::Session,
        Reject::Payload,
    ];

    /// Counter suffix.
    pub fn name(self) -> &'static str {
        match self {
            Reject::Truncated => "truncated",
            Reject::Header => "header",
            Reject::Direction => "direction",
            Reject::Auth => "auth",
            Reject::Replay => "replay",
            Reject::Session => "session",
            Reject::Payload => "payload",
        }
    }
}

impl Header {
    /// The 32 header bytes.
    pub fn encode(&self) -> [u8; HEADER_LEN] {
        let mut h = [0u8; HEADER_LEN];
        h[0..2].copy_from_slice(&MAGIC);
        h[2] = VERSION;
        h[3] = self.kind as u8;
        h[4] = self.kind.direction() as u8;
        h[5] = 0;
        h[6..8].copy_from_slice(&self.len.to_le_bytes());
        h[8..16].copy_from_slice(&self.sender.to_le_bytes());
        h[16..24].copy_from_slice(&self.receiver.to_le_bytes());
        h[24..32].copy_from_slice(&self.seq.to_le_bytes());
        h
    }

    /// Check and decode the header of datagram `d` for a receiver of frames travelling
    /// `incoming`: every check that needs no key (sizes, magic, version, kind, direction,
    /// flags, length field). Never panics.
    pub fn decode(d: &[u8], incoming: Direction) -> Result<Header, Reject> {
        if d.len() < OVERHEAD {
            return Err(Reject::Truncated);
        }
        let u64_at = |o: usize| {
            let mut b = [0u8; 8];
            b.copy_from_slice(&d[o..o + 8]);
            u64::from_le_bytes(b)
        };
        if d[0..2] != MAGIC || d[2] != VERSION || d[5] != 0 {
            return Err(Reject::Header);
        }
        let kind = Kind::from_u8(d[3]).ok_or(Reject::Header)?;
        let dir = Direction::from_u8(d[4]).ok_or(Reject::Header)?;
        if dir != kind.direction() {
            return Err(Reject::Header);
        }
        if dir != incoming {
            return Err(Reject::Direction);
        }
        let len = u16::from_le_bytes([d[6], d[7]]);
        let want = OVERHEAD + len as usize;
        if len as usize > MAX_PAYLOAD || d.len() > want {
            return Err(Reject::Header);
        }
        if d.len() < want {
            return Err(Reject::Truncated);
        }
        Ok(Header {
            kind,
            len,
            sender: u64_at(8),
            receiver: u64_at(16),
            seq: u64_at(24),
        })
    }
}

/// The AEAD with one direction's session key.
#[derive(Clone)]
pub struct Sealer {
    aead: XChaCha20Poly1305,
}

impl std::fmt::Debug for Sealer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Sealer(XChaCha20-Poly1305, key redacted)")
    }
}

fn nonce_of(header: &[u8]) -> XNonce {
    let mut n = [0u8; 24];
    n.copy_from_slice(&header[8..32]);
    XNonce::from(n)
}

impl Sealer {
    /// The AEAD keyed with `key` (a session key from the handshake's split()).
    pub fn new(key: &[u8; 32]) -> Self {
        Sealer {
            aead: XChaCha20Poly1305::new(&(*key).into()),
        }
    }

    /// Seal `payload` under `header` (its `len` is set from the payload) into `out` (cleared
    /// first): header ‖ ciphertext ‖ tag. `payload.len()` must be at most [`MAX_PAYLOAD`].
    pub fn seal(&self, header: &Header, payload: &[u8], out: &mut Vec<u8>) {
        assert!(payload.len() <= MAX_PAYLOAD, "payload too large");
        let h = Header {
            len: payload.len() as u16,
            ..*header
        }
        .encode();
        out.clear();
        out.extend_from_slice(&h);
        out.extend_from_slice(payload);
        let tag = self
            .aead
            .encrypt_inout_detached(&nonce_of(&h), &h, (&mut out[HEADER_LEN..]).into())
            .expect("XChaCha20-Poly1305 encrypts any payload of at most MAX_PAYLOAD bytes");
        out.extend_from_slice(tag.as_slice());
    }

    /// Check, authenticate and decrypt datagram `d` (travelling `incoming`); the plaintext goes
    /// to `plain` (cleared first). Never panics: every malformed input is a [`Reject`].
    pub fn open(
        &self,
        d: &[u8],
        incoming: Direction,
        plain: &mut Vec<u8>,
    ) -> Result<Header, Reject> {
        let h = Header::decode(d, incoming)?;
        let body = &d[HEADER_LEN..d.len() - TAG_LEN];
        let tag = Tag::try_from(&d[d.len() - TAG_LEN..]).map_err(|_| Reject::Truncated)?;
        plain.clear();
        plain.extend_from_slice(body);
        self.aead
            .decrypt_inout_detached(
                &nonce_of(&d[..HEADER_LEN]),
                &d[..HEADER_LEN],
                plain.as_mut_slice().into(),
                &tag,
            )
            .map_err(|_| {
                plain.clear();
                Reject::Auth
            })?;
        Ok(h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(kind: Kind) -> Header {
        Header {
            kind,
            len: 0,
            sender: 0x1111,
            receiver: 0x2222,
            seq: 7,
        }
    }

    #[test]
    fn seal_then_open_round_trips_and_every_bit_flip_is_rejected() {
        let s = Sealer::new(&[7u8; 32]);
        let mut d = Vec::new();
        s.seal(&header(Kind::Torque), b"hello torque", &mut d);
        assert_eq!(d.len(), OVERHEAD + 12);
        let mut p = Vec::new();
        let h = s.open(&d, Direction::ControllerToPlant, &mut p).unwrap();
        assert_eq!(p, b"hello torque");
        assert_eq!(h.seq, 7);
        assert_eq!(h.len, 12);
        for bit in 0..d.len() * 8 {
            let mut x = d.clone();
            x[bit / 8] ^= 1 << (bit % 8);
            assert!(
                s.open(&x, Direction::ControllerToPlant, &mut p).is_err(),
                "bit {bit}"
            );
        }
        // Wrong key.
        let other = Sealer::new(&[8u8; 32]);
        assert_eq!(
            other.open(&d, Direction::ControllerToPlant, &mut p),
            Err(Reject::Auth)
        );
        // Reflected to its sender.
        assert_eq!(
            s.open(&d, Direction::PlantToController, &mut p),
            Err(Reject::Direction)
        );
        // Every truncation.
        for n in 0..d.len() {
            assert_eq!(
                s.open(&d[..n], Direction::ControllerToPlant, &mut p),
                Err(Reject::Truncated),
                "{n}"
            );
        }
        // Trailing bytes.
        let mut long = d.clone();
        long.push(0);
        assert_eq!(
            s.open(&long, Direction::ControllerToPlant, &mut p),
            Err(Reject::Header)
        );
    }

    #[test]
    fn kinds_have_distinct_codes_and_round_trip() {
        for k in Kind::ALL {
            assert_eq!(Kind::from_u8(k as u8), Some(k));
            assert_eq!(Kind::ALL[k.index()], k);
        }
        assert_eq!(Kind::from_u8(0), None);
        assert_eq!(Kind::from_u8(0xff), None);
    }

    #[test]
    fn empty_payload_is_valid() {
        let s = Sealer::new(&[1u8; 32]);
        let mut d = Vec::new();
        s.seal(&header(Kind::Sensor), &[], &mut d);
        let mut p = vec![1, 2, 3];
        s.open(&d, Direction::PlantToController, &mut p).unwrap();
        assert!(p.is_empty());
    }
}
