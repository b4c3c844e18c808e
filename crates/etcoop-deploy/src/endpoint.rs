//! One program's end of the link: the UDP socket, a reader thread that stamps every datagram
//! on arrival, the AEAD, this side's session id and sequence counter, the peer's session and
//! replay window, the sending-side impairer, and the counters.
//!
//! Acceptance of an incoming datagram, in this order (the first failing check names the
//! counter; nothing of a rejected datagram is used):
//! 1. header checks and AEAD verification ([`Sealer::open`]);
//! 2. session: before a peer is bound, the receiver session id must be this side's (or, on
//!    the plant, 0 in a Hello); after, the sender must be the bound peer as well;
//! 3. replay window of the bound peer (fresh sequence number);
//! 4. payload decoding for the session's dimensions.
use crate::error::DeployError;
use crate::frame::{Direction, Header, Kind, Reject, Sealer, MAX_DATAGRAM};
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
    sealer: Sealer,
    outgoing: Direction,
    gate: Gate,
    seq: u64,
    impair: Impairer,
    /// Counters.
    pub counters: Counters,
    payload: Vec<u8>,
    sealed: Vec<u8>,
}

/// The receiving half without a socket: judges datagrams (header, AEAD, session, replay window,
/// payload) and counts. The fuzz targets drive it directly.
pub struct Gate {
    sealer: Sealer,
    incoming: Direction,
    session: u64,
    open_hello: bool,
    peer: Option<(u64, ReplayWindow)>,
    dims: Dims,
    plain: Vec<u8>,
}

impl Gate {
    /// A gate for frames travelling `incoming`, to this side's `session`; `open_hello`: accept
    /// Hello frames of any session before a peer is bound.
    pub fn new(
        key: &[u8; 32],
        incoming: Direction,
        session: u64,
        open_hello: bool,
        dims: Dims,
    ) -> Self {
        Gate {
            sealer: Sealer::new(key),
            incoming,
            session,
            open_hello,
            peer: None,
            dims,
            plain: Vec::with_capacity(MAX_DATAGRAM),
        }
    }

    /// See [`Endpoint::bind_peer`].
    pub fn bind_peer(&mut self, peer: u64, seq: u64) {
        self.peer = Some((peer, ReplayWindow::starting_at(seq)));
    }

    /// The bound peer's session id.
    pub fn peer_session(&self) -> Option<u64> {
        self.peer.as_ref().map(|p| p.0)
    }

    /// Judge datagram `d`: its header, the sender's clock and the payload, or why it is
    /// dropped. A fresh authentic datagram uses up its sequence number. Never panics.
    pub fn judge(&mut self, d: &[u8]) -> Result<(Header, u64, Message), Reject> {
        let h = self.sealer.open(d, self.incoming, &mut self.plain)?;
        let hello = h.kind == Kind::Hello && h.receiver == 0;
        match &self.peer {
            None => {
                if h.sender == 0 || !(h.receiver == self.session || (self.open_hello && hello)) {
                    return Err(Reject::Session);
                }
            }
            Some((peer, window)) => {
                if h.sender != *peer || !(h.receiver == self.session || hello) {
                    return Err(Reject::Session);
                }
                if !window.check(h.seq) {
                    return Err(Reject::Replay);
                }
            }
        }
        if let Some((_, window)) = &mut self.peer {
            // Authentic and fresh: its number is used up whatever the payload holds.
            window.accept(h.seq);
        }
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
    /// Bind a UDP socket at `addr` for the side sending `outgoing` frames. `open_hello`: accept
    /// Hello frames from any session before a peer is bound (the plant).
    pub fn bind(
        addr: SocketAddr,
        key: &[u8; 32],
        outgoing: Direction,
        open_hello: bool,
        dims: Dims,
        impair: Impairer,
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
        Ok(Endpoint {
            socket,
            rx,
            alive,
            reader: Some(reader),
            stash: None,
            sealer: Sealer::new(key),
            outgoing,
            gate: Gate::new(key, incoming, random_session()?, open_hello, dims),
            seq: 0,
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

    /// Seal `msg` for session `receiver` and send it to `to` (through the impairer).
    pub fn send_to(&mut self, to: SocketAddr, receiver: u64, msg: &Message) {
        self.seq += 1;
        msg.encode(wall_ns(), &mut self.payload);
        let h = Header {
            kind: msg.kind(),
            len: 0,
            sender: self.gate.session,
            receiver,
            seq: self.seq,
        };
        self.sealer.seal(&h, &self.payload, &mut self.sealed);
        let name = msg.kind().name();
        *self.counters.sent_by_kind.entry(name).or_default() += 1;
        let (socket, errors) = (&self.socket, &mut self.counters.send_errors);
        let passed = self
            .impair
            .submit(Instant::now(), to, &self.sealed, &mut |to, d| {
                if socket.send_to(d, to).is_err() {
                    *errors += 1;
                }
            });
        *self.counters.wire_by_kind.entry(name).or_default() += passed;
    }

    /// Send `msg` to the bound peer at `to`.
    pub fn send(&mut self, to: SocketAddr, msg: &Message) {
        let r = self.peer_session().unwrap_or(0);
        self.send_to(to, r, msg);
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
    use crate::message::examples;

    const DIMS: Dims = Dims {
        nj: 6,
        k3: 6,
        spatial: false,
    };

    fn sealed(m: &Message, sender: u64, receiver: u64, seq: u64) -> Vec<u8> {
        let mut p = Vec::new();
        m.encode(1, &mut p);
        let mut d = Vec::new();
        Sealer::new(&[3; 32]).seal(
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
        let mut g = Gate::new(&[3; 32], Direction::ControllerToPlant, plant, true, DIMS);
        let mut c = Counters::default();
        // Before binding: a Hello of any session, frames to this session.
        assert!(g.accept(&sealed(&hello, ctrl, 0, 1), &mut c).is_ok());
        assert!(g
            .accept(&sealed(&torque, old_ctrl, plant, 5), &mut c)
            .is_ok());
        assert_eq!(
            g.accept(&sealed(&torque, ctrl, 999, 6), &mut c).err(),
            Some(Reject::Session)
        );
        g.bind_peer(ctrl, 2);
        // A frame recorded in an old session, replayed: another session.
        assert_eq!(
            g.accept(&sealed(&torque, old_ctrl, plant, 50), &mut c)
                .err(),
            Some(Reject::Session)
        );
        // Handshake frames of this session are old now.
        assert_eq!(
            g.accept(&sealed(&hello, ctrl, 0, 1), &mut c).err(),
            Some(Reject::Replay)
        );
        let d = sealed(&torque, ctrl, plant, 3);
        assert!(g.accept(&d, &mut c).is_ok());
        assert_eq!(g.accept(&d, &mut c).err(), Some(Reject::Replay));
        // The plant's own frames reflected back to it.
        let sensor = examples(DIMS)[4].clone();
        assert_eq!(
            g.accept(&sealed(&sensor, plant, ctrl, 4), &mut c).err(),
            Some(Reject::Direction)
        );
        // Authentic and fresh but the wrong size for the session.
        let mut small = Gate::new(
            &[3; 32],
            Direction::ControllerToPlant,
            plant,
            true,
            Dims {
                nj: 5,
                k3: 6,
                spatial: false,
            },
        );
        assert_eq!(
            small.accept(&sealed(&torque, ctrl, plant, 9), &mut c).err(),
            Some(Reject::Payload)
        );
        assert_eq!(c.datagrams_received, 9);
        assert_eq!(c.accepted, 3);
        assert_eq!(c.rejected, 6);
        assert_eq!(
            (
                c.rejected_session,
                c.rejected_replay,
                c.rejected_direction,
                c.rejected_payload
            ),
            (2, 2, 1, 1)
        );
    }
}
