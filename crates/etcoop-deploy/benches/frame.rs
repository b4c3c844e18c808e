//! Cost of one datagram on the deployment's hot path (docs/deploy.md, "Measured"): encoding and
//! sealing a sensor frame of the paper's size (the plant, every sample), and the receive gate
//! on an authentic sensor frame (header checks, XChaCha20-Poly1305 under the session key,
//! session, payload decode:
//! the controller, every sample), on a forged one (the tag fails: what a flood costs) and on
//! one refused by the header (bad magic: no AEAD work).
use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use etcoop_deploy::endpoint::Gate;
use etcoop_deploy::frame::{Direction, Header, Kind, Reject};
use etcoop_deploy::fuzzing::{session, CONTROLLER_SESSION, DIMS, KEY, PLANT_SESSION};
use etcoop_deploy::message::{examples, Message};

fn sensor() -> Message {
    examples(DIMS)
        .into_iter()
        .find(|m| m.kind() == Kind::Sensor)
        .expect("the examples hold a sensor frame")
}

fn header(seq: u64) -> Header {
    Header {
        kind: Kind::Sensor,
        len: 0,
        sender: PLANT_SESSION,
        receiver: CONTROLLER_SESSION,
        seq,
    }
}

fn bench(c: &mut Criterion) {
    let m = sensor();
    let keys = session().keys();
    let sealer = &keys.to_controller;
    let (mut payload, mut datagram) = (Vec::with_capacity(2048), Vec::with_capacity(2048));
    m.encode(1, &mut payload);
    sealer.seal(&header(1), &payload, &mut datagram);
    let bytes = datagram.len() as u64;
    let mut g = c.benchmark_group("deploy_frame");
    g.throughput(Throughput::Bytes(bytes));
    let mut seq = 1u64;
    g.bench_function("encode_and_seal_sensor", |b| {
        b.iter(|| {
            seq += 1;
            m.encode(seq, &mut payload);
            sealer.seal(&header(seq), black_box(&payload), &mut datagram);
            black_box(datagram.len())
        })
    });
    sealer.seal(&header(1), &payload, &mut datagram);
    // An unbound controller gate: no replay window, so the same datagram is accepted each time.
    let mut gate = Gate::new(&KEY, Direction::PlantToController, CONTROLLER_SESSION, DIMS);
    gate.insert_keys(PLANT_SESSION, session().keys());
    assert!(gate.judge(&datagram).is_ok());
    g.bench_function("gate_accepts_sensor", |b| {
        b.iter(|| black_box(gate.judge(black_box(&datagram)).is_ok()))
    });
    let mut forged = datagram.clone();
    let last = forged.len() - 1;
    forged[last] ^= 1;
    assert_eq!(gate.judge(&forged).unwrap_err(), Reject::Auth);
    g.bench_function("gate_rejects_forged", |b| {
        b.iter(|| black_box(gate.judge(black_box(&forged)).is_err()))
    });
    let mut garbage = datagram.clone();
    garbage[0] ^= 0xff;
    assert_eq!(gate.judge(&garbage).unwrap_err(), Reject::Header);
    g.bench_function("gate_rejects_bad_header", |b| {
        b.iter(|| black_box(gate.judge(black_box(&garbage)).is_err()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
