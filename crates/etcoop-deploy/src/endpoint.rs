//! One program's end of the link: the UDP socket, a reader thread that stamps every datagram
//! on arrival, the Noise handshake and the session keys it gives, this side's session id and
//! sequence counter, the peer's session and replay window, the sending-side impairer, and the
//! counters.
//!
//! Acceptance of an incoming datagram, in this order (the first failing check names the
//! counter; nothing of a rejected datagram is used):
//! 1. header checks ([`Header::decode`]);
//! 2. authenticity: a transport frame verifies under the keys of the session it names as
//!    sender (no keys for it: `auth`); a handshake frame is the one already taken (the same
//!    bytes) or its Noise message reads ([`crate::handshake`]);
//! 3. session: the receiver session id must be this side's (0 in a handshake-init); after
//!    binding, the sender must be the bound peer;
//! 4. replay window of the bound peer (fresh sequence number);
//! 5. payload decoding for the session's dimensions.
use crate::error::DeployError;
use crate::frame::{Direction, Header, Kind, Reject, MAX_DATAGRAM};
use crate::handshake::{check_init, respond, Initiator, KeyLog, SessionKeys};
use crate::impair::{ImpairCounters, Impairer};
use crate::message::{Dims, Message};
use crate::replay::ReplayWindow;
use serde::Serialize;
use std::collections::BTreeMap;
use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, TryRecvError};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// Nanoseconds since the UNIX epoch on this host's clock.
pub fn wall_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

/// A datagram as the reader thread received it.
#[derive(Clone, Debug)]
pub struct Datagram {
    /// Arrival (monotonic clock).
    pub at: Instant,
    /// Arrival (wall clock, ns since the epoch).
    pub wall_ns: u64,
    /// Sender address.
    pub src: SocketAddr,
    /// The bytes.
    pub bytes: Vec<u8>,
}

/// An accepted datagram.
#[derive(Clone, Debug)]
pub struct Incoming {
    /// Arrival (monotonic clock).
    pub at: Instant,
    /// Arrival (wall clock, ns).
    pub wall_ns: u64,
    /// Sender address.
    pub src: SocketAddr,
    /// Its header.
    pub header: Header,
    /// The sender's clock at encoding (ns since the epoch).
    pub sent_ns: u64,
    /// The payload.
    pub msg: Message,
}

impl Incoming {
    /// One-way latency from the sender's clock to this host's, s (meaningful when the clocks
    /// agree: exactly on one host).
    pub fn one_way_s(&self) -> f64 {
        (self.wall_ns as i128 - self.sent_ns as i128) as f64 * 1e-9
    }
}

/// Counters of one endpoint (`rejected` = the sum of the `rejected_*`).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Counters {
    /// Datagrams the socket delivered.
    pub datagrams_received: u64,
    /// Accepted (authentic, fresh, well-formed).
    pub accepted: u64,
    /// Accepted but of no use in the current state (e.g. a duplicate Welcome).
    pub ignored: u64,
    /// Dropped, all classes.
    pub rejected: u64,
    /// Dropped: too short for its header or for the length it declares.
    pub rejected_truncated: u64,
    /// Dropped: bad magic, version, kind, flags or length field.
    pub rejected_header: u64,
    /// Dropped: a direction this side never receives (e.g. its own frames reflected).
    pub rejected_direction: u64,
    /// Dropped: forged or altered (the tag did not verify).
    pub rejected_auth: u64,
    /// Dropped: replayed (sequence number seen or older than the window).
    pub rejected_replay: u64,
    /// Dropped: authentic but of another session.
    pub rejected_session: u64,
    /// Dropped: authentic and fresh but with a malformed payload.
    pub rejected_payload: u64,
    /// Datagrams handed to the impairer, by kind.
    pub sent_by_kind: BTreeMap<&'static str, u64>,
    /// Copies the impairer let through (to the wire now or later), by kind.
    pub wire_by_kind: BTreeMap<&'static str, u64>,
    /// Accepted, by kind.
    pub received_by_kind: BTreeMap<&'static str, u64>,
    /// Socket send errors (the datagram is lost).
    pub send_errors: u64,
}

impl Counters {
    fn reject(&mut self, r: Reject) {
        self.rejected += 1;
        *match r {
            Reject::Truncated => &mut self.rejected_truncated,
            Reject::Header => &mut self.rejected_header,
            Reject::Direction => &mut self.rejected_direction,
            Reject::Auth => &mut self.rejected_auth,
            Reject::Replay => &mut self.rejected_replay,
            Reject::Session => &mut self.rejected_session,
            Reject::Payload => &mut self.rejected_payload,
        } += 1;
    }

    /// The `rejected` and `rejected_*` counters as a JSON map (the summary's
    /// `communication.rejected*`).
    pub fn rejected_map(&self) -> BTreeMap<String, serde_json::Value> {
        let mut m = BTreeMap::new();
        m.insert("rejected".to_string(), self.rejected.into());
        for (k, v) in [
            ("truncated", self.rejected_truncated),
            ("header", self.rejected_header),
            ("direction", self.rejected_direction),
            ("auth", self.rejected_auth),
            ("replay", self.rejected_replay),
            ("session", self.rejected_session),
            ("payload", self.rejected_payload),
        ] {
            m.insert(format!("rejected_{k}"), v.into());
        }
        m
    }

    /// A count by kind (0 if none).
    pub fn by_kind(map: &BTreeMap<&'static str, u64>, k: Kind) -> u64 {
        map.get(k.name()).copied().unwrap_or(0)
    }
}

/// One end of the link.
pub struct Endpoint {
    socket: Arc<UdpSocket>,
    rx: Receiver<Datagram>,
    alive: Arc<AtomicBool>,
    reader: Option<JoinHandle<()>>,
    stash: Option<Datagram>,
    outgoing: Direction,
    gate: Gate,
    impair: Impairer,
    /// Counters.
    pub counters: Counters,
    payload: Vec<u8>,
    sealed: Vec<u8>,
}

/// Handshakes the plant keeps open at once (a further handshake-init evicts the oldest).
pub const MAX_PENDING: usize = 16;

/// A peer session whose handshake is complete: its keys and the handshake frames, kept to tell
/// a repeated handshake frame (the network's duplicate, a replay) from a forged one.
struct Peer {
    session: u64,
    keys: SessionKeys,
    /// The peer's handshake datagram (the init on the plant, the response on the controller).
    theirs: Vec<u8>,
    /// This side's answer to it (the plant's response; empty on the controller).
    ours: Vec<u8>,
}

/// The receiving half without a socket: the Noise handshake, then judges datagrams (header,
/// AEAD under the session's keys, session, replay window, payload) and counts. It also numbers
/// this side's datagrams. The fuzz targets drive it directly.
pub struct Gate {
    psk: [u8; 32],
    incoming: Direction,
    session: u64,
    seq: u64,
    key_log: Option<KeyLog>,
    /// The controller's handshake in progress.
    initiator: Option<Initiator>,
    /// Sessions with keys: the controller's plant, or the plant's controllers (at most
    /// [`MAX_PENDING`], one once bound).
    peers: Vec<Peer>,
    peer: Option<(u64, ReplayWindow)>,
    dims: Dims,
    plain: Vec<u8>,
}

impl Gate {
    /// A gate for frames travelling `incoming` to this side's `session`, with the pre-shared
    /// key `psk` for the handshake. The plant (incoming controller → plant) answers
    /// handshake-inits; the controller starts a handshake with [`Gate::start_handshake`].
    pub fn new(psk: &[u8; 32], incoming: Direction, session: u64, dims: Dims) -> Self {
        Gate {
            psk: *psk,
            incoming,
            session,
            seq: 0,
            key_log: None,
            initiator: None,
            peers: Vec::new(),
            peer: None,
            dims,
            plain: Vec::with_capacity(MAX_DATAGRAM),
        }
    }

    /// Log the ephemeral secret of every handshake of this gate (tests, diagnostics).
    pub fn set_key_log(&mut self, log: Option<KeyLog>) {
        self.key_log = log;
    }

    fn is_plant(&self) -> bool {
        self.incoming == Direction::ControllerToPlant
    }

    /// The next sequence number of a datagram this side sends.
    pub fn next_seq(&mut self) -> u64 {
        self.seq += 1;
        self.seq
    }

    /// Install the keys of a completed handshake with `session` (the fuzz targets and tests;
    /// the endpoint gets them from the handshake).
    pub fn insert_keys(&mut self, session: u64, keys: SessionKeys) {
        self.add_peer(Peer {
            session,
            keys,
            theirs: Vec::new(),
            ours: Vec::new(),
        });
    }

    fn add_peer(&mut self, p: Peer) {
        self.peers.retain(|q| q.session != p.session);
        if self.peers.len() >= MAX_PENDING {
            self.peers.remove(0);
        }
        self.peers.push(p);
    }

    fn keys_of(&self, session: u64) -> Option<&Peer> {
        self.peers.iter().find(|p| p.session == session)
    }

    /// The controller: the handshake-init datagram to send, starting a handshake (with a
    /// fresh ephemeral key) unless one is under way. `None` once the handshake is complete.
    pub fn start_handshake(&mut self) -> Result<Option<&[u8]>, DeployError> {
        if !self.peers.is_empty() {
            return Ok(None);
        }
        if self.initiator.is_none() {
            let seq = self.next_seq();
            let i = Initiator::start(&self.psk, self.session, seq, self.key_log.as_ref(), None)
                .map_err(DeployError::Handshake)?;
            self.initiator = Some(i);
        }
        Ok(self.initiator.as_ref().map(|i| i.datagram()))
    }

    /// The controller: start from the given handshake state (tests and the fuzz targets fix
    /// its ephemeral key).
    pub fn set_initiator(&mut self, i: Initiator) {
        self.initiator = Some(i);
    }

    /// Whether this side has the keys of a session (the controller: its handshake is done).
    pub fn has_keys(&self) -> bool {
        !self.peers.is_empty()
    }

    /// The plant's response datagram to the handshake-init of `session`.
    pub fn response_to(&self, session: u64) -> Option<&[u8]> {
        self.keys_of(session)
            .map(|p| p.ours.as_slice())
            .filter(|d| !d.is_empty())
    }

    /// See [`Endpoint::bind_peer`]. The keys of every other session are dropped.
    pub fn bind_peer(&mut self, peer: u64, seq: u64) {
        self.peers.retain(|p| p.session == peer);
        self.initiator = None;
        self.peer = Some((peer, ReplayWindow::starting_at(seq)));
    }

    /// The bound peer's session id.
    pub fn peer_session(&self) -> Option<u64> {
        self.peer.as_ref().map(|p| p.0)
    }

    /// The session frames go to: the bound peer, else (the controller) the plant whose
    /// handshake is done.
    pub fn destination(&self) -> Option<u64> {
        match self.peer_session() {
            Some(p) => Some(p),
            None if self.is_plant() => None,
            None => self.peers.first().map(|p| p.session),
        }
    }

    /// Seal `payload` as a frame of `kind` to session `receiver` with the next sequence
    /// number into `out`. `false` (nothing written) without keys for `receiver`.
    pub fn seal(&mut self, kind: Kind, receiver: u64, payload: &[u8], out: &mut Vec<u8>) -> bool {
        let seq = self.seq + 1;
        let outgoing = kind.direction();
        let Some(p) = self.keys_of(receiver) else {
            return false;
        };
        let sealer = match outgoing {
            Direction::ControllerToPlant => &p.keys.to_plant,
            Direction::PlantToController => &p.keys.to_controller,
        };
        let h = Header {
            kind,
            len: 0,
            sender: self.session,
            receiver,
            seq,
        };
        sealer.seal(&h, payload, out);
        self.seq = seq;
        true
    }

    /// The bound peer's window: `Err(Replay)` if `seq` is not fresh (then nothing changes).
    fn check_window(&self, sender: u64, seq: u64) -> Result<(), Reject> {
        match &self.peer {
            None => Ok(()),
            Some((peer, window)) => {
                if sender != *peer {
                    Err(Reject::Session)
                } else if !window.check(seq) {
                    Err(Reject::Replay)
                } else {
                    Ok(())
                }
            }
        }
    }

    fn use_up(&mut self, seq: u64) {
        if let Some((_, window)) = &mut self.peer {
            window.accept(seq);
        }
    }

    /// A handshake frame: one already taken (the same bytes) is authentic, and is judged by
    /// session and window; otherwise the Noise message is read.
    fn judge_handshake(&mut self, d: &[u8], h: &Header) -> Result<Message, Reject> {
        let known = self
            .keys_of(h.sender)
            .is_some_and(|p| !p.theirs.is_empty() && p.theirs == d);
        let plant = self.is_plant();
        if known {
            self.check_window(h.sender, h.seq)?;
            self.use_up(h.seq);
        } else if plant {
            // Checking an init needs only the PSK (no DH); answering it costs one.
            let hs = check_init(&self.psk, d, h, self.key_log.as_ref())?;
            if h.sender == 0 || h.receiver != 0 || self.peer.is_some() {
                return Err(Reject::Session);
            }
            let seq = self.next_seq();
            let (ours, keys) =
                respond(hs, self.session, h.sender, seq).map_err(|_| Reject::Auth)?;
            self.add_peer(Peer {
                session: h.sender,
                keys,
                theirs: d.to_vec(),
                ours,
            });
        } else {
            let Some(i) = self.initiator.as_mut() else {
                return Err(Reject::Auth);
            };
            match i.finish(d, h)? {
                Some(keys) => {
                    self.initiator = None;
                    if h.sender == 0 || h.receiver != self.session {
                        return Err(Reject::Session);
                    }
                    self.add_peer(Peer {
                        session: h.sender,
                        keys,
                        theirs: d.to_vec(),
                        ours: Vec::new(),
                    });
                }
                None => {
                    // The Noise message was authentic but its header altered: this handshake
                    // state is spent, the next init starts another.
                    self.initiator = None;
                    return Err(Reject::Auth);
                }
            }
        }
        Ok(if plant {
            Message::HandshakeInit
        } else {
            Message::HandshakeResponse
        })
    }

    /// Judge datagram `d`: its header, the sender's clock and the payload, or why it is
    /// dropped. A fresh authentic datagram uses up its sequence number. Never panics.
    pub fn judge(&mut self, d: &[u8]) -> Result<(Header, u64, Message), Reject> {
        let h = Header::decode(d, self.incoming)?;
        if matches!(h.kind, Kind::HandshakeInit | Kind::HandshakeResponse) {
            let m = self.judge_handshake(d, &h)?;
            return Ok((h, 0, m));
        }
        // Only a session with keys can have sealed it: anything else is not authentic.
        let p = self
            .peers
            .iter()
            .find(|p| p.session == h.sender)
            .ok_or(Reject::Auth)?;
        let sealer = match self.incoming {
            Direction::ControllerToPlant => &p.keys.to_plant,
            Direction::PlantToController => &p.keys.to_controller,
        };
        sealer.open(d, self.incoming, &mut self.plain)?;
        if h.sender == 0 || h.receiver != self.session {
            return Err(Reject::Session);
        }
        self.check_window(h.sender, h.seq)?;
        // Authentic and fresh: its number is used up whatever the payload holds.
        self.use_up(h.seq);
        let (sent_ns, msg) =
            Message::decode(h.kind, &self.plain, self.dims).map_err(|_| Reject::Payload)?;
        Ok((h, sent_ns, msg))
    }

    /// [`Gate::judge`] and count the verdict in `c`.
    pub fn accept(&mut self, d: &[u8], c: &mut Counters) -> Result<(Header, u64, Message), Reject> {
        let r = self.judge(d);
        c.datagrams_received += 1;
        match &r {
            Ok((_, _, m)) => {
                c.accepted += 1;
                *c.received_by_kind.entry(m.kind().name()).or_default() += 1;
            }
            Err(e) => c.reject(*e),
        }
        r
    }
}

/// A fresh random session id (never 0).
pub fn random_session() -> Result<u64, DeployError> {
    loop {
        let s = getrandom::u64().map_err(|e| DeployError::Random(e.to_string()))?;
        if s != 0 {
            return Ok(s);
        }
    }
}

impl Endpoint {
    /// Bind a UDP socket at `addr` for the side sending `outgoing` frames, with the
    /// pre-shared key `psk` for the handshake. `key_log`: see [`KeyLog`].
    pub fn bind(
        addr: SocketAddr,
        psk: &[u8; 32],
        outgoing: Direction,
        dims: Dims,
        impair: Impairer,
        key_log: Option<KeyLog>,
    ) -> Result<Self, DeployError> {
        let sock_err = |what: &'static str, e: std::io::Error| DeployError::Socket {
            what,
            addr: addr.to_string(),
            source: e,
        };
        let socket = UdpSocket::bind(addr).map_err(|e| sock_err("binding", e))?;
        socket
            .set_read_timeout(Some(Duration::from_millis(100)))
            .map_err(|e| sock_err("configuring", e))?;
        let socket = Arc::new(socket);
        let (tx, rx) = mpsc::channel();
        let alive = Arc::new(AtomicBool::new(true));
        let reader = {
            let (socket, alive) = (socket.clone(), alive.clone());
            std::thread::Builder::new()
                .name("etcoop-udp-reader".into())
                .spawn(move || {
                    let mut buf = vec![0u8; 65536];
                    while alive.load(Ordering::Relaxed) {
                        match socket.recv_from(&mut buf) {
                            Ok((n, src)) => {
                                let d = Datagram {
                                    at: Instant::now(),
                                    wall_ns: wall_ns(),
                                    src,
                                    bytes: buf[..n].to_vec(),
                                };
                                if tx.send(d).is_err() {
                                    break;
                                }
                            }
                            // Timeouts (to look at `alive`) and ICMP errors of earlier sends.
                            Err(_) => continue,
                        }
                    }
                })
                .map_err(|e| sock_err("starting the reader for", e))?
        };
        let incoming = match outgoing {
            Direction::PlantToController => Direction::ControllerToPlant,
            Direction::ControllerToPlant => Direction::PlantToController,
        };
        let mut gate = Gate::new(psk, incoming, random_session()?, dims);
        gate.set_key_log(key_log);
        Ok(Endpoint {
            socket,
            rx,
            alive,
            reader: Some(reader),
            stash: None,
            outgoing,
            gate,
            impair,
            counters: Counters::default(),
            payload: Vec::with_capacity(MAX_DATAGRAM),
            sealed: Vec::with_capacity(MAX_DATAGRAM),
        })
    }

    /// The bound local address.
    pub fn local_addr(&self) -> std::io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// This side's session id.
    pub fn session(&self) -> u64 {
        self.gate.session
    }

    /// The bound peer's session id.
    pub fn peer_session(&self) -> Option<u64> {
        self.gate.peer_session()
    }

    /// Direction of the frames this side sends.
    pub fn outgoing(&self) -> Direction {
        self.outgoing
    }

    /// Bind the peer session `peer` by its accepted frame `seq`: from now on only frames of
    /// that session with a sequence number above `seq` (and not yet seen) are fresh.
    pub fn bind_peer(&mut self, peer: u64, seq: u64) {
        self.gate.bind_peer(peer, seq);
    }

    /// Whether the handshake is done (the controller has its session keys).
    pub fn has_keys(&self) -> bool {
        self.gate.has_keys()
    }

    /// The impairer's counters.
    pub fn impair_counters(&self) -> ImpairCounters {
        self.impair.counters
    }

    /// The impairer.
    pub fn impairer(&self) -> &Impairer {
        &self.impair
    }

    /// Count an accepted datagram as ignored.
    pub fn ignore(&mut self) {
        self.counters.ignored += 1;
    }

    fn submit(&mut self, to: SocketAddr, kind: Kind, datagram: &[u8]) {
        let name = kind.name();
        *self.counters.sent_by_kind.entry(name).or_default() += 1;
        let (socket, errors) = (&self.socket, &mut self.counters.send_errors);
        let passed = self
            .impair
            .submit(Instant::now(), to, datagram, &mut |to, d| {
                if socket.send_to(d, to).is_err() {
                    *errors += 1;
                }
            });
        *self.counters.wire_by_kind.entry(name).or_default() += passed;
    }

    /// Seal `msg` for session `receiver` and send it to `to` (through the impairer). Without
    /// keys for `receiver` nothing is sent and a send error is counted.
    pub fn send_to(&mut self, to: SocketAddr, receiver: u64, msg: &Message) {
        msg.encode(wall_ns(), &mut self.payload);
        if !self
            .gate
            .seal(msg.kind(), receiver, &self.payload, &mut self.sealed)
        {
            self.counters.send_errors += 1;
            return;
        }
        let sealed = std::mem::take(&mut self.sealed);
        self.submit(to, msg.kind(), &sealed);
        self.sealed = sealed;
    }

    /// Send `msg` to the session at `to`: the bound peer, or (the controller, before binding)
    /// the plant whose handshake is done.
    pub fn send(&mut self, to: SocketAddr, msg: &Message) {
        let r = self.gate.destination().unwrap_or(0);
        self.send_to(to, r, msg);
    }

    /// The controller: send the handshake-init to `to` (the same datagram again until the
    /// response comes; a fresh handshake if the last one was spent). `Ok(false)`: the
    /// handshake is done, nothing sent.
    pub fn send_init(&mut self, to: SocketAddr) -> Result<bool, DeployError> {
        let Some(d) = self.gate.start_handshake()? else {
            return Ok(false);
        };
        self.sealed.clear();
        self.sealed.extend_from_slice(d);
        let sealed = std::mem::take(&mut self.sealed);
        self.submit(to, Kind::HandshakeInit, &sealed);
        self.sealed = sealed;
        Ok(true)
    }

    /// The plant: send its handshake response for the controller session `session` to `to`
    /// (the same datagram for every copy of that controller's init).
    pub fn send_response(&mut self, to: SocketAddr, session: u64) {
        let Some(d) = self.gate.response_to(session) else {
            self.counters.send_errors += 1;
            return;
        };
        self.sealed.clear();
        self.sealed.extend_from_slice(d);
        let sealed = std::mem::take(&mut self.sealed);
        self.submit(to, Kind::HandshakeResponse, &sealed);
        self.sealed = sealed;
    }

    /// Send held (delayed) copies that are due.
    pub fn flush(&mut self) {
        let (socket, errors) = (&self.socket, &mut self.counters.send_errors);
        self.impair.flush(Instant::now(), &mut |to, d| {
            if socket.send_to(d, to).is_err() {
                *errors += 1;
            }
        });
    }

    /// Wait (at most `max`) until every held copy is sent.
    pub fn drain(&mut self, max: Duration) {
        let end = Instant::now() + max;
        while let Some(due) = self.impair.next_due() {
            let now = Instant::now();
            if now >= end {
                break;
            }
            if due > now {
                std::thread::sleep((due - now).min(end - now));
            }
            self.flush();
        }
    }

    fn next_datagram(&mut self, deadline: Instant) -> Option<Datagram> {
        if let Some(d) = self.stash.take() {
            if d.at <= deadline {
                return Some(d);
            }
            self.stash = Some(d);
            return None;
        }
        loop {
            self.flush();
            let now = Instant::now();
            let wake = self.impair.next_due().map_or(deadline, |t| t.min(deadline));
            let r = if wake > now {
                self.rx.recv_timeout(wake - now)
            } else {
                self.rx.try_recv().map_err(|e| match e {
                    TryRecvError::Empty => RecvTimeoutError::Timeout,
                    TryRecvError::Disconnected => RecvTimeoutError::Disconnected,
                })
            };
            match r {
                Ok(d) if d.at <= deadline => return Some(d),
                Ok(d) => {
                    self.stash = Some(d);
                    return None;
                }
                Err(RecvTimeoutError::Timeout) => {
                    if Instant::now() >= deadline {
                        return None;
                    }
                }
                Err(RecvTimeoutError::Disconnected) => {
                    let now = Instant::now();
                    if deadline > now {
                        std::thread::sleep(deadline - now);
                    }
                    return None;
                }
            }
        }
    }

    /// Judge one datagram: `Ok(accepted)` or the reason it was dropped (counted).
    pub fn accept(&mut self, d: &Datagram) -> Result<Incoming, Reject> {
        let (header, sent_ns, msg) = self.gate.accept(&d.bytes, &mut self.counters)?;
        Ok(Incoming {
            at: d.at,
            wall_ns: d.wall_ns,
            src: d.src,
            header,
            sent_ns,
            msg,
        })
    }

    /// The next accepted datagram arriving by `deadline`, or `None` at the deadline. Rejected
    /// datagrams are counted and skipped; held copies are sent when due meanwhile.
    pub fn poll(&mut self, deadline: Instant) -> Option<Incoming> {
        while let Some(d) = self.next_datagram(deadline) {
            if let Ok(inc) = self.accept(&d) {
                return Some(inc);
            }
        }
        None
    }
}

impl Drop for Endpoint {
    fn drop(&mut self) {
        self.alive.store(false, Ordering::Relaxed);
        if let Some(h) = self.reader.take() {
            let _ = h.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::Sealer;
    use crate::handshake::Initiator;
    use crate::message::examples;

    const DIMS: Dims = Dims {
        nj: 6,
        k3: 6,
        spatial: false,
    };

    fn keys(n: u8) -> SessionKeys {
        SessionKeys::from_split(&[n; 32], &[n + 1; 32])
    }

    fn sealed(k: &SessionKeys, m: &Message, sender: u64, receiver: u64, seq: u64) -> Vec<u8> {
        let mut p = Vec::new();
        m.encode(1, &mut p);
        let mut d = Vec::new();
        let s: &Sealer = match m.kind().direction() {
            Direction::ControllerToPlant => &k.to_plant,
            Direction::PlantToController => &k.to_controller,
        };
        s.seal(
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

    #[test]
    fn sessions_replays_and_reflections_are_told_apart() {
        let (plant, ctrl, old_ctrl) = (11u64, 22u64, 33u64);
        let torque = examples(DIMS)[5].clone();
        let hello = examples(DIMS)[0].clone();
        let (k, old) = (keys(3), keys(7));
        let mut g = Gate::new(&[3; 32], Direction::ControllerToPlant, plant, DIMS);
        g.insert_keys(ctrl, k.clone());
        g.insert_keys(old_ctrl, old.clone());
        let mut c = Counters::default();
        // Before binding: frames of any session with keys, addressed to this side.
        assert!(g
            .accept(&sealed(&k, &hello, ctrl, plant, 1), &mut c)
            .is_ok());
        assert!(g
            .accept(&sealed(&old, &torque, old_ctrl, plant, 5), &mut c)
            .is_ok());
        assert_eq!(
            g.accept(&sealed(&k, &torque, ctrl, 999, 6), &mut c).err(),
            Some(Reject::Session)
        );
        // Sealed with another session's keys: not authentic.
        assert_eq!(
            g.accept(&sealed(&old, &torque, ctrl, plant, 7), &mut c)
                .err(),
            Some(Reject::Auth)
        );
        g.bind_peer(ctrl, 2);
        // A frame of another session, replayed after binding: its keys are gone.
        assert_eq!(
            g.accept(&sealed(&old, &torque, old_ctrl, plant, 50), &mut c)
                .err(),
            Some(Reject::Auth)
        );
        // Handshake frames of this session are old now.
        assert_eq!(
            g.accept(&sealed(&k, &hello, ctrl, plant, 1), &mut c).err(),
            Some(Reject::Replay)
        );
        let d = sealed(&k, &torque, ctrl, plant, 3);
        assert!(g.accept(&d, &mut c).is_ok());
        assert_eq!(g.accept(&d, &mut c).err(), Some(Reject::Replay));
        // The plant's own frames reflected back to it.
        let sensor = examples(DIMS)[4].clone();
        assert_eq!(
            g.accept(&sealed(&k, &sensor, plant, ctrl, 4), &mut c).err(),
            Some(Reject::Direction)
        );
        // Authentic and fresh but the wrong size for the session.
        let mut small = Gate::new(
            &[3; 32],
            Direction::ControllerToPlant,
            plant,
            Dims {
                nj: 5,
                k3: 6,
                spatial: false,
            },
        );
        small.insert_keys(ctrl, k.clone());
        assert_eq!(
            small
                .accept(&sealed(&k, &torque, ctrl, plant, 9), &mut c)
                .err(),
            Some(Reject::Payload)
        );
        assert_eq!(c.datagrams_received, 10);
        assert_eq!(c.accepted, 3);
        assert_eq!(c.rejected, 7);
        assert_eq!(
            (
                c.rejected_session,
                c.rejected_auth,
                c.rejected_replay,
                c.rejected_direction,
                c.rejected_payload
            ),
            (1, 2, 2, 1, 1)
        );
    }

    #[test]
    fn the_handshake_between_two_gates_gives_keys_and_its_frames_are_judged() {
        let psk = [5u8; 32];
        let (plant, ctrl) = (0x11u64, 0x22u64);
        let mut p = Gate::new(&psk, Direction::ControllerToPlant, plant, DIMS);
        let mut c = Gate::new(&psk, Direction::PlantToController, ctrl, DIMS);
        let mut pc = Counters::default();
        let mut cc = Counters::default();
        let init = c.start_handshake().unwrap().unwrap().to_vec();
        // Another PSK: not authentic.
        let mut stranger = Gate::new(&[6u8; 32], Direction::ControllerToPlant, plant, DIMS);
        assert_eq!(stranger.judge(&init).err(), Some(Reject::Auth));
        // The plant answers, and answers a copy with the same response.
        assert!(matches!(
            p.accept(&init, &mut pc),
            Ok((_, _, Message::HandshakeInit))
        ));
        let resp = p.response_to(ctrl).unwrap().to_vec();
        assert!(p.accept(&init, &mut pc).is_ok());
        assert_eq!(p.response_to(ctrl).unwrap(), &resp[..]);
        // A response whose tag fails leaves the controller's handshake usable.
        let mut bad = resp.clone();
        *bad.last_mut().unwrap() ^= 1;
        assert_eq!(c.accept(&bad, &mut cc).err(), Some(Reject::Auth));
        assert!(!c.has_keys());
        assert!(matches!(
            c.accept(&resp, &mut cc),
            Ok((_, _, Message::HandshakeResponse))
        ));
        assert!(c.has_keys());
        assert_eq!(c.start_handshake().unwrap(), None);
        assert_eq!(c.destination(), Some(plant));
        // Transport both ways under the new keys.
        let mut pay = Vec::new();
        examples(DIMS)[0].encode(1, &mut pay);
        let mut d = Vec::new();
        assert!(c.seal(Kind::Hello, plant, &pay, &mut d));
        let (h, _, m) = p.accept(&d, &mut pc).unwrap();
        assert_eq!(m, examples(DIMS)[0]);
        assert_eq!(h.seq, 2);
        assert!(!c.seal(Kind::Hello, 999, &pay, &mut d), "no keys for 999");
        // Bound: a replayed init or response is a replay; a new init of another controller
        // is authentic but of another session.
        p.bind_peer(ctrl, h.seq);
        c.bind_peer(plant, 1);
        assert_eq!(p.accept(&init, &mut pc).err(), Some(Reject::Replay));
        assert_eq!(c.accept(&resp, &mut cc).err(), Some(Reject::Replay));
        let other = Initiator::start(&psk, 0x33, 1, None, None).unwrap();
        assert_eq!(
            p.accept(other.datagram(), &mut pc).err(),
            Some(Reject::Session)
        );
        // A response to another controller's handshake: not authentic here.
        let mut c2 = Gate::new(&psk, Direction::PlantToController, ctrl, DIMS);
        c2.start_handshake().unwrap();
        assert_eq!(c2.judge(&resp).err(), Some(Reject::Auth));
    }

    #[test]
    fn an_altered_response_header_spends_the_handshake_and_the_next_init_is_fresh() {
        let psk = [5u8; 32];
        let mut p = Gate::new(&psk, Direction::ControllerToPlant, 1, DIMS);
        let mut c = Gate::new(&psk, Direction::PlantToController, 2, DIMS);
        let init = c.start_handshake().unwrap().unwrap().to_vec();
        p.judge(&init).unwrap();
        let mut resp = p.response_to(2).unwrap().to_vec();
        resp[24] ^= 1; // the sequence number
        assert_eq!(c.judge(&resp).err(), Some(Reject::Auth));
        let init2 = c.start_handshake().unwrap().unwrap().to_vec();
        assert_ne!(init, init2);
        // The plant answers the new init (same session) with a new response.
        p.judge(&init2).unwrap();
        let resp2 = p.response_to(2).unwrap().to_vec();
        assert!(c.judge(&resp2).is_ok());
        assert!(c.has_keys());
    }

    #[test]
    fn the_plant_keeps_at_most_max_pending_handshakes() {
        let psk = [5u8; 32];
        let mut p = Gate::new(&psk, Direction::ControllerToPlant, 1, DIMS);
        for s in 0..(MAX_PENDING as u64 + 4) {
            let i = Initiator::start(&psk, 100 + s, 1, None, None).unwrap();
            p.judge(i.datagram()).unwrap();
        }
        assert_eq!(p.peers.len(), MAX_PENDING);
        assert!(p.response_to(100).is_none());
        assert!(p.response_to(100 + MAX_PENDING as u64 + 3).is_some());
    }
}
