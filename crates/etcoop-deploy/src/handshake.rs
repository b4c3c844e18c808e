//! The key agreement: the Noise protocol framework's `Noise_NNpsk0_25519_ChaChaPoly_BLAKE2s`
//! (crate `snow`, its pure-Rust resolver), with the key file's 32 bytes as the pre-shared key.
//!
//! ```text
//! controller (initiator)                          plant (responder)
//!   HandshakeInit:     psk, e  ──────────────>    checks with the PSK (no DH)
//!            <────── HandshakeResponse: e, ee     (one DH, a fresh ephemeral per session)
//!   both: split() → one XChaCha20-Poly1305 key per direction for this session
//! ```
//!
//! Each handshake message travels in a frame of its own kind: the 32-byte header in clear, then
//! the Noise message (32-byte ephemeral public key, the encrypted payload, the 16-byte tag), so
//! the frame is `32 + 64 + 16` bytes with `L = 64` like any other. The Noise payload is a copy
//! of the frame's header; the receiver accepts the message only if the decrypted copy equals the
//! header in clear, which authenticates every header bit (Noise has no associated data per
//! handshake message). The prologue binds the frame version.
//!
//! The transport keys come from the handshake's split() (`dangerously_get_raw_split`, the same
//! HKDF of the chaining key as Noise's own transport ciphers) and key the frame's AEAD
//! ([`Sealer`]): initiator → responder for controller → plant, the other for plant →
//! controller. The frame's nonce, associated data, sequence numbers and replay window are
//! unchanged (docs/deploy.md). The keys depend on the ephemeral-ephemeral DH, so the key file
//! alone does not decrypt a recorded session (forward secrecy); the handshake-init's payload is
//! readable with the PSK, and that payload is only a copy of the clear header.
use crate::frame::{Header, Kind, Reject, Sealer, HEADER_LEN, OVERHEAD, TAG_LEN};
use snow::params::{CipherChoice, DHChoice, HashChoice};
use snow::resolvers::{CryptoResolver, DefaultResolver};
use snow::types::{Cipher, Dh, Hash, Random};
use snow::{Builder, HandshakeState};
use std::sync::{Arc, Mutex};

/// The Noise protocol name.
pub const PROTOCOL: &str = "Noise_NNpsk0_25519_ChaChaPoly_BLAKE2s";
/// The prologue both sides mix into the handshake hash.
pub const PROLOGUE: &[u8] = b"etcoop-deploy frame version 2";
/// Bytes of a Noise handshake message: ephemeral public key, encrypted header copy, tag.
pub const NOISE_LEN: usize = 32 + HEADER_LEN + TAG_LEN;
/// The frame's length field of a handshake frame (the Noise message less its tag).
pub const HANDSHAKE_L: u16 = (NOISE_LEN - TAG_LEN) as u16;
/// Bytes of a handshake datagram.
pub const HANDSHAKE_DATAGRAM: usize = OVERHEAD + HANDSHAKE_L as usize;

/// The two AEADs of one session, keyed by the handshake's split().
#[derive(Clone, Debug)]
pub struct SessionKeys {
    /// Controller → plant (Noise's initiator → responder key).
    pub to_plant: Sealer,
    /// Plant → controller (responder → initiator).
    pub to_controller: Sealer,
}

impl SessionKeys {
    /// Keys from the two raw split() outputs (initiator → responder first).
    pub fn from_split(to_plant: &[u8; 32], to_controller: &[u8; 32]) -> Self {
        SessionKeys {
            to_plant: Sealer::new(to_plant),
            to_controller: Sealer::new(to_controller),
        }
    }
}

/// Diagnostics and tests only: collects the ephemeral secret key of every handshake made by the
/// endpoint it is given to. Whoever holds one of them and the key file can decrypt that
/// session's recorded traffic. The command line never installs one.
#[derive(Clone, Default)]
pub struct KeyLog(Arc<Mutex<Vec<[u8; 32]>>>);

impl std::fmt::Debug for KeyLog {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("KeyLog(redacted)")
    }
}

impl KeyLog {
    /// An empty log.
    pub fn new() -> Self {
        Self::default()
    }

    /// The ephemeral secrets logged so far, in the order they were drawn.
    pub fn secrets(&self) -> Vec<[u8; 32]> {
        self.0.lock().map(|v| v.clone()).unwrap_or_default()
    }
}

/// The default resolver, with an RNG that copies each 32-byte draw (an ephemeral secret) into
/// a [`KeyLog`].
struct LoggingResolver(KeyLog);

struct LoggingRng {
    inner: Box<dyn Random>,
    log: KeyLog,
}

impl Random for LoggingRng {
    fn try_fill_bytes(&mut self, dest: &mut [u8]) -> Result<(), snow::Error> {
        self.inner.try_fill_bytes(dest)?;
        if let (Ok(k), Ok(mut v)) = (<[u8; 32]>::try_from(&*dest), self.log.0.lock()) {
            v.push(k);
        }
        Ok(())
    }
}

impl CryptoResolver for LoggingResolver {
    fn resolve_rng(&self) -> Option<Box<dyn Random>> {
        Some(Box::new(LoggingRng {
            inner: DefaultResolver.resolve_rng()?,
            log: self.0.clone(),
        }))
    }
    fn resolve_dh(&self, choice: &DHChoice) -> Option<Box<dyn Dh>> {
        DefaultResolver.resolve_dh(choice)
    }
    fn resolve_hash(&self, choice: &HashChoice) -> Option<Box<dyn Hash>> {
        DefaultResolver.resolve_hash(choice)
    }
    fn resolve_cipher(&self, choice: &CipherChoice) -> Option<Box<dyn Cipher>> {
        DefaultResolver.resolve_cipher(choice)
    }
}

fn noise_error(e: snow::Error) -> String {
    format!("the Noise handshake ({PROTOCOL}) failed: {e}")
}

/// A handshake state for one side: `psk` at position 0, the prologue, and (tests and the fuzz
/// targets) an optional fixed ephemeral secret.
pub fn handshake_state(
    psk: &[u8; 32],
    initiator: bool,
    log: Option<&KeyLog>,
    fixed_ephemeral: Option<&[u8; 32]>,
) -> Result<HandshakeState, String> {
    let params = PROTOCOL.parse().map_err(noise_error)?;
    let b = match log {
        Some(l) => Builder::with_resolver(params, Box::new(LoggingResolver(l.clone()))),
        None => Builder::new(params),
    };
    let mut b = b
        .psk(0, psk)
        .and_then(|b| b.prologue(PROLOGUE))
        .map_err(noise_error)?;
    if let Some(e) = fixed_ephemeral {
        b = b.fixed_ephemeral_key_for_testing_only(e);
    }
    if initiator {
        b.build_initiator()
    } else {
        b.build_responder()
    }
    .map_err(noise_error)
}

/// Write the handshake frame of `header` (kind, sessions, sequence number; its length is set
/// here) with `hs`, whose turn it is: header ‖ Noise message.
pub fn write_frame(hs: &mut HandshakeState, header: &Header) -> Result<Vec<u8>, String> {
    let h = Header {
        len: HANDSHAKE_L,
        ..*header
    }
    .encode();
    let mut d = vec![0u8; HANDSHAKE_DATAGRAM];
    d[..HEADER_LEN].copy_from_slice(&h);
    let n = hs
        .write_message(&h, &mut d[HEADER_LEN..])
        .map_err(noise_error)?;
    if n != NOISE_LEN {
        return Err(format!(
            "the Noise handshake message has {n} bytes, {NOISE_LEN} expected"
        ));
    }
    Ok(d)
}

/// Read handshake datagram `d` (header `h`, already checked) with `hs`. `Ok(true)`: the Noise
/// message verified and its header copy equals the clear header. `Ok(false)`: the Noise
/// message verified (so `hs` moved on) but the header was altered. `Err(Auth)`: the Noise
/// message did not verify (`hs` is unchanged).
pub fn read_frame(hs: &mut HandshakeState, d: &[u8], h: &Header) -> Result<bool, Reject> {
    if h.len != HANDSHAKE_L || d.len() != HANDSHAKE_DATAGRAM {
        return Err(Reject::Auth);
    }
    let mut copy = [0u8; NOISE_LEN];
    let n = hs
        .read_message(&d[HEADER_LEN..], &mut copy)
        .map_err(|_| Reject::Auth)?;
    Ok(n == HEADER_LEN && copy[..HEADER_LEN] == d[..HEADER_LEN])
}

/// The session keys of a finished handshake.
pub fn split(hs: &mut HandshakeState) -> SessionKeys {
    let (i2r, r2i) = hs.dangerously_get_raw_split();
    SessionKeys::from_split(&i2r, &r2i)
}

/// The controller's handshake in progress: its Noise state and its handshake-init datagram
/// (sent again, byte for byte, until the response comes).
pub struct Initiator {
    hs: HandshakeState,
    datagram: Vec<u8>,
}

impl Initiator {
    /// Start a handshake from session `sender` with the frame number `seq`.
    pub fn start(
        psk: &[u8; 32],
        sender: u64,
        seq: u64,
        log: Option<&KeyLog>,
        fixed_ephemeral: Option<&[u8; 32]>,
    ) -> Result<Self, String> {
        let mut hs = handshake_state(psk, true, log, fixed_ephemeral)?;
        let datagram = write_frame(
            &mut hs,
            &Header {
                kind: Kind::HandshakeInit,
                len: 0,
                sender,
                receiver: 0,
                seq,
            },
        )?;
        Ok(Initiator { hs, datagram })
    }

    /// The handshake-init datagram.
    pub fn datagram(&self) -> &[u8] {
        &self.datagram
    }

    /// Read the plant's response. `Ok(Some(keys))`: the handshake is complete. `Ok(None)`: the
    /// Noise message verified but its header was altered in transit, so this state is spent
    /// and a new handshake must start. `Err(Auth)`: not a response to this handshake.
    pub fn finish(&mut self, d: &[u8], h: &Header) -> Result<Option<SessionKeys>, Reject> {
        if read_frame(&mut self.hs, d, h)? {
            Ok(Some(split(&mut self.hs)))
        } else {
            Ok(None)
        }
    }
}

/// The plant's side: check a handshake-init datagram `d` (header `h`) with the PSK. On success,
/// the responder state whose turn it is to answer.
pub fn check_init(
    psk: &[u8; 32],
    d: &[u8],
    h: &Header,
    log: Option<&KeyLog>,
) -> Result<HandshakeState, Reject> {
    let mut hs = handshake_state(psk, false, log, None).map_err(|_| Reject::Auth)?;
    if read_frame(&mut hs, d, h)? {
        Ok(hs)
    } else {
        Err(Reject::Auth)
    }
}

/// The plant's answer to a checked handshake-init: the response datagram (from session
/// `sender` to `receiver`, frame number `seq`) and the session keys.
pub fn respond(
    mut hs: HandshakeState,
    sender: u64,
    receiver: u64,
    seq: u64,
) -> Result<(Vec<u8>, SessionKeys), String> {
    let d = write_frame(
        &mut hs,
        &Header {
            kind: Kind::HandshakeResponse,
            len: 0,
            sender,
            receiver,
            seq,
        },
    )?;
    Ok((d, split(&mut hs)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::Direction;

    #[test]
    fn both_sides_agree_on_fresh_keys_and_a_wrong_psk_fails() {
        let psk = [9u8; 32];
        let mut i = Initiator::start(&psk, 7, 1, None, None).unwrap();
        let d = i.datagram().to_vec();
        assert_eq!(d.len(), HANDSHAKE_DATAGRAM);
        let h = Header::decode(&d, Direction::ControllerToPlant).unwrap();
        assert_eq!(h.kind, Kind::HandshakeInit);
        assert!(check_init(&[8u8; 32], &d, &h, None).is_err());
        let hs = check_init(&psk, &d, &h, None).unwrap();
        let (r, plant_keys) = respond(hs, 11, 7, 1).unwrap();
        let rh = Header::decode(&r, Direction::PlantToController).unwrap();
        let ctrl_keys = i.finish(&r, &rh).unwrap().unwrap();
        let mut out = Vec::new();
        let mut plain = Vec::new();
        let th = Header {
            kind: Kind::Hello,
            len: 0,
            sender: 7,
            receiver: 11,
            seq: 2,
        };
        ctrl_keys.to_plant.seal(&th, b"payload", &mut out);
        plant_keys
            .to_plant
            .open(&out, Direction::ControllerToPlant, &mut plain)
            .unwrap();
        assert_eq!(plain, b"payload");
        // The PSK itself (the previous scheme) opens nothing.
        assert_eq!(
            Sealer::new(&psk).open(&out, Direction::ControllerToPlant, &mut plain),
            Err(Reject::Auth)
        );
        // Another handshake with the same PSK gives other keys.
        let i2 = Initiator::start(&psk, 7, 1, None, None).unwrap();
        assert_ne!(i2.datagram(), &d[..]);
        let (_, other) =
            respond(check_init(&psk, i2.datagram(), &h, None).unwrap(), 11, 7, 1).unwrap();
        assert_eq!(
            other
                .to_plant
                .open(&out, Direction::ControllerToPlant, &mut plain),
            Err(Reject::Auth)
        );
    }

    #[test]
    fn an_altered_header_is_refused_and_every_bit_flip_of_the_init_fails() {
        let psk = [3u8; 32];
        let i = Initiator::start(&psk, 5, 1, None, None).unwrap();
        let d = i.datagram().to_vec();
        let h = Header::decode(&d, Direction::ControllerToPlant).unwrap();
        assert!(check_init(&psk, &d, &h, None).is_ok());
        for bit in 0..d.len() * 8 {
            let mut x = d.clone();
            x[bit / 8] ^= 1 << (bit % 8);
            if let Ok(xh) = Header::decode(&x, Direction::ControllerToPlant) {
                assert!(check_init(&psk, &x, &xh, None).is_err(), "bit {bit}");
            }
        }
        // A response whose header was altered spends the initiator (Ok(None)), and one that
        // does not verify leaves it usable.
        let mut i = Initiator::start(&psk, 5, 1, None, None).unwrap();
        let hs = check_init(&psk, i.datagram(), &h, None).unwrap();
        let (r, _) = respond(hs, 6, 5, 1).unwrap();
        let rh = Header::decode(&r, Direction::PlantToController).unwrap();
        let mut tag_flip = r.clone();
        tag_flip[r.len() - 1] ^= 1;
        assert_eq!(i.finish(&tag_flip, &rh).err(), Some(Reject::Auth));
        let mut seq_flip = r.clone();
        seq_flip[24] ^= 1;
        let sh = Header::decode(&seq_flip, Direction::PlantToController).unwrap();
        assert!(matches!(i.finish(&seq_flip, &sh), Ok(None)));
    }

    #[test]
    fn the_key_log_holds_the_ephemeral_that_reproduces_the_init() {
        let psk = [4u8; 32];
        let log = KeyLog::new();
        let i = Initiator::start(&psk, 5, 1, Some(&log), None).unwrap();
        let s = log.secrets();
        assert_eq!(s.len(), 1);
        let again = Initiator::start(&psk, 5, 1, None, Some(&s[0])).unwrap();
        assert_eq!(again.datagram(), i.datagram());
        assert_eq!(format!("{log:?}"), "KeyLog(redacted)");
    }
}
