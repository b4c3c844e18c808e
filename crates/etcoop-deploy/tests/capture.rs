//! Forward secrecy of the deployment (docs/deploy.md, "Threat model"): a lockstep session is
//! recorded datagram by datagram through a relay, then attacked with the key file alone. Every
//! attempt must fail to recover a single payload. The positive control decrypts the same
//! recording with the controller's ephemeral secret (captured through the endpoint's key log)
//! and, separately, with the plant's, so the recording is complete and the attempts could
//! have succeeded.
use etcoop_deploy::frame::{Direction, Header, Kind, Reject, Sealer, HEADER_LEN};
use etcoop_deploy::handshake::{
    check_init, handshake_state, read_frame, respond, split, write_frame, Initiator, SessionKeys,
};
use etcoop_deploy::message::Message;
use etcoop_deploy::{
    control, dims, serve_plant, ControlOptions, ControlOutcome, Impairment, Key, KeyLog, Mode,
    Outcome, PlantOptions, Served,
};
use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc, Mutex};
use std::time::Duration;

/// A datagram on the wire: its direction and bytes.
type Record = (Direction, Vec<u8>);

/// A relay between the controller and the plant that records every datagram it forwards.
struct Relay {
    front: SocketAddr,
    log: Arc<Mutex<Vec<Record>>>,
    stop: Arc<AtomicBool>,
}

impl Relay {
    fn start(plant: SocketAddr) -> Relay {
        let front = UdpSocket::bind("127.0.0.1:0").unwrap();
        let back = UdpSocket::bind("127.0.0.1:0").unwrap();
        for s in [&front, &back] {
            s.set_read_timeout(Some(Duration::from_millis(20))).unwrap();
        }
        let addr = front.local_addr().unwrap();
        let (front, back) = (Arc::new(front), Arc::new(back));
        let ctrl: Arc<Mutex<Option<SocketAddr>>> = Arc::new(Mutex::new(None));
        let log = Arc::new(Mutex::new(Vec::new()));
        let stop = Arc::new(AtomicBool::new(false));
        for toward_plant in [true, false] {
            let (rx, tx) = if toward_plant {
                (front.clone(), back.clone())
            } else {
                (back.clone(), front.clone())
            };
            let (ctrl, log, stop) = (ctrl.clone(), log.clone(), stop.clone());
            std::thread::spawn(move || {
                let mut buf = vec![0u8; 65536];
                while !stop.load(Ordering::Relaxed) {
                    let Ok((n, src)) = rx.recv_from(&mut buf) else {
                        continue;
                    };
                    let (to, dir) = if toward_plant {
                        *ctrl.lock().unwrap() = Some(src);
                        (plant, Direction::ControllerToPlant)
                    } else {
                        match *ctrl.lock().unwrap() {
                            Some(a) => (a, Direction::PlantToController),
                            None => continue,
                        }
                    };
                    log.lock().unwrap().push((dir, buf[..n].to_vec()));
                    let _ = tx.send_to(&buf[..n], to);
                }
            });
        }
        Relay {
            front: addr,
            log,
            stop,
        }
    }
}

impl Drop for Relay {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

struct Session {
    psk: [u8; 32],
    wire: Vec<Record>,
    controller_secrets: Vec<[u8; 32]>,
    plant_secrets: Vec<[u8; 32]>,
    samples: u64,
    dims: etcoop_deploy::message::Dims,
}

/// One lockstep session of `paper` (0.3 s) through the recording relay.
fn record_session() -> Session {
    let mut psk = [0u8; 32];
    getrandom::fill(&mut psk).unwrap();
    let c = etcoop_scenario::load("paper", &["duration=0.3".to_string()]).unwrap();
    let (plant_log, ctrl_log) = (KeyLog::new(), KeyLog::new());
    let popts = PlantOptions {
        listen: "127.0.0.1:0".parse().unwrap(),
        key: Key(psk),
        mode: Mode::Lockstep,
        impair: Impairment::default(),
        timeout: Duration::from_secs(10),
        wait: Duration::from_secs(60),
        wall_time: false,
        stop: Arc::new(AtomicBool::new(false)),
        key_log: Some(plant_log.clone()),
    };
    let (tx, rx) = mpsc::channel();
    let pc = c.clone();
    let plant = std::thread::spawn(move || {
        serve_plant(&pc, &popts, &mut |a| tx.send(a).unwrap(), &mut |_| {}).unwrap()
    });
    let plant_addr = rx.recv_timeout(Duration::from_secs(60)).unwrap();
    let relay = Relay::start(plant_addr);
    let copts = ControlOptions {
        connect: relay.front,
        key: Key(psk),
        mode: Mode::Lockstep,
        impair: Impairment::default(),
        timeout: Duration::from_secs(10),
        stop: Arc::new(AtomicBool::new(false)),
        key_log: Some(ctrl_log.clone()),
    };
    let run = control(&c, &copts, &mut |_| {}).unwrap();
    assert_eq!(run.outcome, ControlOutcome::Finished);
    let samples = match plant.join().unwrap() {
        Served::Ran(r) => {
            assert_eq!(r.outcome, Outcome::Finished);
            r.output.trace.nrows() as u64
        }
        other => panic!("no run: {other:?}"),
    };
    // The relay forwards until it is dropped; the session is over.
    std::thread::sleep(Duration::from_millis(100));
    let wire = relay.log.lock().unwrap().clone();
    drop(relay);
    Session {
        psk,
        wire,
        controller_secrets: ctrl_log.secrets(),
        plant_secrets: plant_log.secrets(),
        samples,
        dims: dims(&c),
    }
}

fn header(d: &[u8], dir: Direction) -> Header {
    Header::decode(d, dir).expect("a recorded datagram has a valid header")
}

fn only(wire: &[Record], kind: Kind) -> (Header, Vec<u8>) {
    let v: Vec<_> = wire
        .iter()
        .filter(|(dir, d)| header(d, *dir).kind == kind)
        .collect();
    assert!(!v.is_empty(), "no {kind:?} recorded");
    // Retransmissions of a handshake frame are the same datagram.
    assert!(v.iter().all(|(_, d)| *d == v[0].1), "{kind:?} differs");
    (header(&v[0].1, v[0].0), v[0].1.clone())
}

/// The payloads of every transport datagram that `keys` open.
fn decrypt_all(wire: &[Record], keys: &SessionKeys) -> Vec<(Kind, Vec<u8>)> {
    let mut out = Vec::new();
    let mut plain = Vec::new();
    for (dir, d) in wire {
        let h = header(d, *dir);
        if matches!(h.kind, Kind::HandshakeInit | Kind::HandshakeResponse) {
            continue;
        }
        let s = match dir {
            Direction::ControllerToPlant => &keys.to_plant,
            Direction::PlantToController => &keys.to_controller,
        };
        if s.open(d, *dir, &mut plain).is_ok() {
            out.push((h.kind, plain.clone()));
        }
    }
    out
}

#[test]
fn a_recorded_session_resists_the_key_file_and_opens_with_the_ephemeral_secret() {
    let s = record_session();
    let transport: Vec<&Record> = s
        .wire
        .iter()
        .filter(|(dir, d)| {
            !matches!(
                header(d, *dir).kind,
                Kind::HandshakeInit | Kind::HandshakeResponse
            )
        })
        .collect();
    let sensors = transport
        .iter()
        .filter(|(dir, d)| header(d, *dir).kind == Kind::Sensor)
        .count() as u64;
    assert!(
        sensors > 0 && s.samples > 0,
        "{sensors} sensor frames recorded"
    );
    let (ih, init) = only(&s.wire, Kind::HandshakeInit);
    let (rh, response) = only(&s.wire, Kind::HandshakeResponse);
    eprintln!(
        "recorded {} datagrams ({} transport, {sensors} sensor frames, {} samples)",
        s.wire.len(),
        transport.len(),
        s.samples
    );

    // 1. The previous scheme: the key file's bytes as the AEAD key.
    let mut plain = Vec::new();
    let old = Sealer::new(&s.psk);
    for (dir, d) in &s.wire {
        assert_eq!(old.open(d, *dir, &mut plain), Err(Reject::Auth));
    }

    // 2. Play the plant with the PSK against the recorded init: the init verifies (its
    //    payload is only the clear header), but the keys of that new response open nothing.
    let hs = check_init(&s.psk, &init, &ih, None).expect("the recorded init is authentic");
    let (forged_response, keys) = respond(hs, rh.sender, ih.sender, rh.seq).unwrap();
    assert_ne!(forged_response, response);
    assert!(decrypt_all(&s.wire, &keys).is_empty());

    // 3. Play the controller with the PSK against the recorded response (a fresh ephemeral:
    //    the recorded one's secret is not in the key file): the response does not verify.
    let mut i = Initiator::start(&s.psk, ih.sender, ih.seq, None, None).unwrap();
    assert_eq!(i.finish(&response, &rh).err(), Some(Reject::Auth));

    // 4. Keys made from the PSK and the public handshake data: the split() of the recorded
    //    init read as the responder, before any DH; the PSK as either direction's key.
    let mut r = handshake_state(&s.psk, false, None, None).unwrap();
    assert_eq!(read_frame(&mut r, &init, &ih), Ok(true));
    assert!(decrypt_all(&s.wire, &split(&mut r)).is_empty());
    assert!(decrypt_all(&s.wire, &SessionKeys::from_split(&s.psk, &s.psk)).is_empty());

    // Positive control: the controller's ephemeral secret (from its key log) reproduces the
    // recorded init byte for byte, reads the recorded response, and its keys open every
    // transport datagram of the session.
    assert_eq!(s.controller_secrets.len(), 1, "one handshake");
    let mut i = Initiator::start(
        &s.psk,
        ih.sender,
        ih.seq,
        None,
        Some(&s.controller_secrets[0]),
    )
    .unwrap();
    assert_eq!(i.datagram(), &init[..]);
    let keys = i
        .finish(&response, &rh)
        .expect("the recorded response is authentic")
        .expect("unaltered");
    let opened = decrypt_all(&s.wire, &keys);
    assert_eq!(opened.len(), transport.len(), "every transport datagram");
    let mut seen_sensors = 0u64;
    for (kind, p) in &opened {
        let (_, m) = Message::decode(*kind, p, s.dims).expect("a payload of the session");
        if let Message::Sensor(x) = m {
            assert!(x.q.iter().all(|v| v.is_finite()));
            seen_sensors += 1;
        }
    }
    assert_eq!(seen_sensors, sensors);

    // And the plant's: it writes the same response from the recorded init.
    assert_eq!(s.plant_secrets.len(), 1, "one handshake");
    let mut r = handshake_state(&s.psk, false, None, Some(&s.plant_secrets[0])).unwrap();
    assert_eq!(read_frame(&mut r, &init, &ih), Ok(true));
    let again = write_frame(&mut r, &rh).unwrap();
    assert_eq!(again, response);
    assert_eq!(decrypt_all(&s.wire, &split(&mut r)).len(), transport.len());
    assert_eq!(init.len(), response.len());
    assert_eq!(&init[HEADER_LEN - 8..HEADER_LEN], &1u64.to_le_bytes());
}
