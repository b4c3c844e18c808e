//! The real deployment, end to end on loopback: `etcoop serve-plant` and `etcoop control` as two
//! processes over authenticated UDP (docs/deploy.md).
//!
//! - lockstep: the pair's trace.csv equals `etcoop run` of the same scenario in the same build,
//!   byte for byte but for the run's parameter-estimate columns `lambda_*` (Λ̂ lives in the
//!   controller program, so the plant's trace has none; docs/outputs.md), also with an adversary in the path (replays, bit flips, truncations, random
//!   datagrams in both directions: every one counted as rejected) and under sending-side loss,
//!   duplication, delay and reordering;
//! - real time under 40 % loss: stable, and the torque datagrams on the wire are exactly the
//!   trigger's transmissions minus the injected losses;
//! - Ctrl-C, a lost peer, a refused controller, bad key files: files written, exit codes.
//!
//! No assertion is on a time: the real-time figures are reported, not bounded.
use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::net::{SocketAddr, UdpSocket};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{mpsc, Arc, Mutex};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_etcoop");

fn scratch(name: &str) -> PathBuf {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("etcoop-deploy-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn key(dir: &Path) -> PathBuf {
    let k = dir.join("key");
    let o = Command::new(BIN)
        .args(["keygen", k.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    k
}

/// A running program and its stderr lines (collected by a thread).
struct Proc {
    child: Child,
    lines: Arc<Mutex<Vec<String>>>,
    rx: mpsc::Receiver<String>,
}

fn spawn(args: &[&str]) -> Proc {
    let mut child = Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("etcoop runs");
    let err = child.stderr.take().unwrap();
    let lines = Arc::new(Mutex::new(Vec::new()));
    let (tx, rx) = mpsc::channel();
    let l2 = lines.clone();
    std::thread::spawn(move || {
        for line in BufReader::new(err).lines().map_while(Result::ok) {
            l2.lock().unwrap().push(line.clone());
            let _ = tx.send(line);
        }
    });
    Proc { child, lines, rx }
}

impl Proc {
    /// Wait for the exit code (panics after `secs`, killing the process).
    fn wait(&mut self, secs: u64) -> i32 {
        let end = Instant::now() + Duration::from_secs(secs);
        loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                // Let the reader thread catch the last lines.
                std::thread::sleep(Duration::from_millis(50));
                return s.code().unwrap_or(-1);
            }
            if Instant::now() > end {
                let _ = self.child.kill();
                panic!("timed out; stderr:\n{}", self.stderr());
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    fn stderr(&self) -> String {
        self.lines.lock().unwrap().join("\n")
    }

    fn signal(&self, sig: &str) {
        let ok = Command::new("kill")
            .args([sig, &self.child.id().to_string()])
            .status()
            .unwrap()
            .success();
        assert!(ok);
    }
}

/// Start `serve-plant` on a free loopback port; its address.
fn plant(args: &[&str]) -> (Proc, SocketAddr) {
    let mut a = vec!["serve-plant", "--listen", "127.0.0.1:0"];
    a.extend_from_slice(args);
    let p = spawn(&a);
    let end = Instant::now() + Duration::from_secs(60);
    loop {
        let line =
            p.rx.recv_timeout(end.saturating_duration_since(Instant::now()))
                .unwrap_or_else(|_| panic!("serve-plant did not start: {}", p.stderr()));
        if let Some(rest) = line.split("listening on ").nth(1) {
            let addr = rest.split_whitespace().next().unwrap().parse().unwrap();
            return (p, addr);
        }
    }
}

fn controller(addr: SocketAddr, args: &[&str]) -> Proc {
    let a = addr.to_string();
    let mut v = vec!["control"];
    v.extend_from_slice(args);
    v.extend_from_slice(&["--connect", &a]);
    spawn(&v)
}

fn reference(dir: &Path, scenario: &str, sets: &[&str]) -> PathBuf {
    let out = dir.join("ref");
    let mut a = vec![
        "run",
        scenario,
        "--out",
        out.to_str().unwrap(),
        "--no-plot",
        "--no-wall-time",
    ];
    for s in sets {
        a.extend_from_slice(&["--set", s]);
    }
    let o = Command::new(BIN).args(&a).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out
}

/// `etcoop run` of `scenario` into `dir/ref` with its exit code (the files are written on 0 and 3).
fn reference_with_code(dir: &Path, scenario: &str, sets: &[&str]) -> (PathBuf, i32) {
    let out = dir.join("ref");
    let mut a = vec![
        "run",
        scenario,
        "--out",
        out.to_str().unwrap(),
        "--no-plot",
        "--no-wall-time",
    ];
    for s in sets {
        a.extend_from_slice(&["--set", s]);
    }
    let o = Command::new(BIN).args(&a).output().unwrap();
    (out, o.status.code().unwrap_or(-1))
}

fn summary(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// A count by kind (absent: none sent).
fn by_kind(v: &Value, ptr: &str) -> u64 {
    v.pointer(ptr).and_then(Value::as_u64).unwrap_or(0)
}

fn u(v: &Value, ptr: &str) -> u64 {
    v.pointer(ptr)
        .and_then(Value::as_u64)
        .unwrap_or_else(|| panic!("{ptr} missing in {v:#}"))
}

/// Run a lockstep pair on `scenario`; the plant's output directory.
fn lockstep_pair(
    dir: &Path,
    scenario: &str,
    plant_extra: &[&str],
    ctrl_extra: &[&str],
    via: Option<&dyn Fn(SocketAddr) -> SocketAddr>,
) -> PathBuf {
    let k = key(dir);
    let out = dir.join("plant");
    let mut pa = vec![
        scenario,
        "--key-file",
        k.to_str().unwrap(),
        "--lockstep",
        "--out",
        out.to_str().unwrap(),
        "--no-plot",
        "--no-wall-time",
    ];
    pa.extend_from_slice(plant_extra);
    let (mut p, addr) = plant(&pa);
    let addr = via.map_or(addr, |f| f(addr));
    let mut ca = vec![scenario, "--key-file", k.to_str().unwrap(), "--lockstep"];
    ca.extend_from_slice(ctrl_extra);
    let mut c = controller(addr, &ca);
    let cc = c.wait(120);
    let pc = p.wait(120);
    assert_eq!(
        (pc, cc),
        (0, 0),
        "plant:\n{}\ncontroller:\n{}",
        p.stderr(),
        c.stderr()
    );
    out
}

/// `trace.csv` of `etcoop run` in `dir` without its `lambda_*` columns (the estimates Λ̂ and
/// their truth, which a plant serving a remote controller does not have), as bytes.
fn run_trace_without_estimates(dir: &Path) -> Vec<u8> {
    let text = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let keep: Vec<bool> = header.iter().map(|c| !c.starts_with("lambda_")).collect();
    let mut out = String::with_capacity(text.len());
    for line in std::iter::once(header.join(",")).chain(lines.map(str::to_string)) {
        let cells: Vec<&str> = line
            .split(',')
            .zip(&keep)
            .filter(|(_, k)| **k)
            .map(|(c, _)| c)
            .collect();
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out.into_bytes()
}

fn assert_same_trace(a: &Path, b: &Path) {
    let x = run_trace_without_estimates(a);
    let y = std::fs::read(b.join("trace.csv")).unwrap();
    assert!(x.len() > 1000);
    assert!(
        x == y,
        "trace.csv differs: {} vs {} bytes",
        x.len(),
        y.len()
    );
}

#[test]
fn lockstep_trace_equals_run_byte_for_byte() {
    let dir = scratch("lockstep");
    let r = reference(&dir, "paper", &[]);
    let out = lockstep_pair(&dir, "paper", &[], &[], None);
    assert_same_trace(&r, &out);
    let s = summary(&out);
    let rs = summary(&r);
    assert_eq!(u(&s, "/communication/rejected"), 0);
    assert_eq!(s["deployment"]["outcome"], "finished");
    // The torque frames on the wire are the trigger's transmissions, and those of `etcoop run`.
    let n = u(&rs, "/communication/transmissions");
    assert_eq!(u(&s, "/deployment/controller/transmissions"), n);
    assert_eq!(u(&s, "/deployment/datagrams_on_wire/torque"), n);
    assert_eq!(u(&s, "/deployment/datagrams_on_wire/torque_received"), n);
    // Every other sample was answered by an authenticated hold.
    assert_eq!(
        u(
            &s,
            "/deployment/controller/session_counters/sent_by_kind/hold"
        ) + n,
        u(&rs, "/communication/evaluations")
    );
    // The simulated part of the summary is that of `etcoop run`.
    for k in ["samples", "plant_steps", "metrics", "network", "controller"] {
        assert_eq!(s[k], rs[k], "{k}");
    }
}

#[test]
fn lockstep_of_a_spatial_scenario_equals_run() {
    let dir = scratch("spatial");
    let sets = ["duration=0.3"];
    let r = reference(&dir, "paper-3d", &sets);
    let out = lockstep_pair(
        &dir,
        "paper-3d",
        &["--set", sets[0]],
        &["--set", sets[0]],
        None,
    );
    assert_same_trace(&r, &out);
}

#[test]
fn a_diverging_lockstep_run_exits_as_run_does_with_the_same_partial_trace() {
    // A joint-speed limit the paper's transient exceeds: `etcoop run` reports the divergence
    // (exit 3, files written); the pair must do the same, on both sides, with the same trace.
    let dir = scratch("diverge");
    let sets = ["plant.max_joint_speed=1"];
    let (r, rc) = reference_with_code(&dir, "paper", &sets);
    assert_eq!(rc, 3, "the reference run should diverge with {sets:?}");
    let k = key(&dir);
    let out = dir.join("plant");
    let (mut p, addr) = plant(&[
        "paper",
        "--key-file",
        k.to_str().unwrap(),
        "--lockstep",
        "--out",
        out.to_str().unwrap(),
        "--no-plot",
        "--no-wall-time",
        "--set",
        sets[0],
    ]);
    let mut c = controller(
        addr,
        &[
            "paper",
            "--key-file",
            k.to_str().unwrap(),
            "--lockstep",
            "--set",
            sets[0],
        ],
    );
    let (cc, pc) = (c.wait(60), p.wait(60));
    assert_eq!((pc, cc), (rc, rc), "{}\n{}", p.stderr(), c.stderr());
    let x = run_trace_without_estimates(&r);
    let y = std::fs::read(out.join("trace.csv")).unwrap();
    assert!(x == y, "partial trace.csv differs");
    let (s, rs) = (summary(&out), summary(&r));
    assert_eq!(s["diverged"], true);
    assert_eq!(s["divergence_reason"], rs["divergence_reason"]);
    assert_eq!(s["samples"], rs["samples"]);
    assert_eq!(s["deployment"]["outcome"], "diverged");
}

/// A man in the middle: forwards every datagram and, after the session is up and until the
/// plant's End, injects with probability 1/2 after each forwarded one a replay (of any earlier
/// datagram of that direction), a copy with one bit flipped, a truncated copy, or random bytes.
struct Adversary {
    front: SocketAddr,
    /// Per direction (0: toward the plant, 1: toward the controller): injected
    /// [replay, flip, truncate, random].
    injected: Arc<Mutex<[[u64; 4]; 2]>>,
    forwarded: Arc<[AtomicU64; 2]>,
    stop: Arc<AtomicBool>,
}

fn xorshift(s: &mut u64) -> u64 {
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    *s
}

impl Adversary {
    fn start(plant: SocketAddr, seed: u64) -> Adversary {
        let front = UdpSocket::bind("127.0.0.1:0").unwrap();
        let back = UdpSocket::bind("127.0.0.1:0").unwrap();
        for s in [&front, &back] {
            s.set_read_timeout(Some(Duration::from_millis(50))).unwrap();
        }
        let front_addr = front.local_addr().unwrap();
        let (front, back) = (Arc::new(front), Arc::new(back));
        let ctrl_addr: Arc<Mutex<Option<SocketAddr>>> = Arc::new(Mutex::new(None));
        let armed = Arc::new(AtomicBool::new(false));
        let ended = Arc::new(AtomicBool::new(false));
        let stop = Arc::new(AtomicBool::new(false));
        let injected = Arc::new(Mutex::new([[0u64; 4]; 2]));
        let forwarded = Arc::new([AtomicU64::new(0), AtomicU64::new(0)]);
        for dir in 0..2 {
            let (rx, tx) = if dir == 0 {
                (front.clone(), back.clone())
            } else {
                (back.clone(), front.clone())
            };
            let (ctrl_addr, armed, ended, stop, injected, forwarded) = (
                ctrl_addr.clone(),
                armed.clone(),
                ended.clone(),
                stop.clone(),
                injected.clone(),
                forwarded.clone(),
            );
            std::thread::spawn(move || {
                let mut rng = seed ^ 0x9e37_79b9_7f4a_7c15u64.wrapping_mul(dir as u64 + 1);
                let mut history: Vec<Vec<u8>> = Vec::new();
                let mut buf = vec![0u8; 65536];
                while !stop.load(Ordering::Relaxed) {
                    let Ok((n, src)) = rx.recv_from(&mut buf) else {
                        continue;
                    };
                    let d = buf[..n].to_vec();
                    let to = if dir == 0 {
                        *ctrl_addr.lock().unwrap() = Some(src);
                        plant
                    } else {
                        if d.get(3) == Some(&0x10) {
                            armed.store(true, Ordering::SeqCst);
                        }
                        if d.get(3) == Some(&0x20) {
                            ended.store(true, Ordering::SeqCst);
                        }
                        match *ctrl_addr.lock().unwrap() {
                            Some(a) => a,
                            None => continue,
                        }
                    };
                    tx.send_to(&d, to).unwrap();
                    forwarded[dir].fetch_add(1, Ordering::Relaxed);
                    history.push(d.clone());
                    if !armed.load(Ordering::SeqCst)
                        || ended.load(Ordering::SeqCst)
                        || xorshift(&mut rng) & 1 == 0
                    {
                        continue;
                    }
                    let class = (xorshift(&mut rng) % 4) as usize;
                    let bad = match class {
                        0 => history[(xorshift(&mut rng) % history.len() as u64) as usize].clone(),
                        1 => {
                            let mut x = d.clone();
                            let bit = (xorshift(&mut rng) % (8 * x.len() as u64)) as usize;
                            x[bit / 8] ^= 1 << (bit % 8);
                            x
                        }
                        2 => d[..(xorshift(&mut rng) % d.len() as u64) as usize].to_vec(),
                        _ => {
                            let len = (xorshift(&mut rng) % 300) as usize;
                            (0..len).map(|_| xorshift(&mut rng) as u8).collect()
                        }
                    };
                    tx.send_to(&bad, to).unwrap();
                    injected.lock().unwrap()[dir][class] += 1;
                }
            });
        }
        Adversary {
            front: front_addr,
            injected,
            forwarded,
            stop,
        }
    }
}

impl Drop for Adversary {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

#[test]
fn lockstep_with_an_adversary_in_both_directions_is_unchanged_and_counts_every_injection() {
    let dir = scratch("adversary");
    let r = reference(&dir, "paper", &[]);
    let adv: Mutex<Option<Adversary>> = Mutex::new(None);
    let via = |plant_addr: SocketAddr| {
        let a = Adversary::start(plant_addr, 0x5eed);
        let f = a.front;
        *adv.lock().unwrap() = Some(a);
        f
    };
    let out = lockstep_pair(&dir, "paper", &[], &[], Some(&via));
    assert_same_trace(&r, &out);
    let a = adv.lock().unwrap().take().unwrap();
    let inj = *a.injected.lock().unwrap();
    let s = summary(&out);
    let plant_rej = &s["communication"];
    let ctrl_rej = &s["deployment"]["controller"]["session_counters"];
    eprintln!(
        "forwarded {:?}; injected toward the plant [replay, flip, truncate, random] = {:?}, toward the controller = {:?}",
        [a.forwarded[0].load(Ordering::Relaxed), a.forwarded[1].load(Ordering::Relaxed)],
        inj[0],
        inj[1]
    );
    for (name, counters, injected) in [
        ("plant", plant_rej, inj[0]),
        ("controller", ctrl_rej, inj[1]),
    ] {
        let total: u64 = injected.iter().sum();
        eprintln!("{name} rejected: {counters}");
        assert!(total > 100, "{name}: only {total} injected");
        assert!(injected.iter().all(|&c| c > 10), "{name}: {injected:?}");
        assert_eq!(
            u(counters, "/rejected"),
            total,
            "{name}: every injection rejected"
        );
        assert_eq!(
            u(counters, "/rejected_replay"),
            injected[0],
            "{name}: replays"
        );
        assert!(u(counters, "/rejected_truncated") >= injected[2], "{name}");
        assert!(u(counters, "/rejected_auth") > 0, "{name}");
        assert_eq!(u(counters, "/rejected_session"), 0, "{name}");
        assert_eq!(u(counters, "/rejected_payload"), 0, "{name}");
    }
}

#[test]
fn lockstep_under_loss_duplication_delay_and_reordering_is_unchanged() {
    let dir = scratch("impaired");
    let sets = ["duration=2"];
    let r = reference(&dir, "paper", &sets);
    let imp = "loss=0.2,delay=1ms,dup=0.05,reorder=0.05";
    let out = lockstep_pair(
        &dir,
        "paper",
        &["--set", sets[0], "--impair", imp],
        &["--set", sets[0], "--impair", imp],
        None,
    );
    assert_same_trace(&r, &out);
    let s = summary(&out);
    let d = &s["deployment"];
    // Losses were repaired by retransmission; duplicates were dropped by the replay window.
    assert!(u(d, "/plant/retransmissions") > 0);
    assert!(u(d, "/controller/resent_answers") > 0);
    let dups_from_ctrl = u(d, "/controller/impairment/counters/duplicated");
    let dups_from_plant = u(d, "/plant/impairment/counters/duplicated");
    assert!(dups_from_ctrl > 0 && dups_from_plant > 0);
    let pr = u(&s, "/communication/rejected_replay");
    let cr = u(d, "/controller/session_counters/rejected_replay");
    assert!(
        pr <= dups_from_ctrl && pr + 2 >= dups_from_ctrl,
        "{pr} {dups_from_ctrl}"
    );
    assert!(
        cr <= dups_from_plant && cr + 2 >= dups_from_plant,
        "{cr} {dups_from_plant}"
    );
    assert_eq!(u(&s, "/communication/rejected"), pr);
}

#[test]
fn real_time_under_40_percent_loss_stays_stable_and_sends_only_the_triggers_frames() {
    let dir = scratch("realtime-loss");
    let k = key(&dir);
    let out = dir.join("plant");
    let sets = ["--set", "duration=4"];
    let mut pa = vec![
        "paper",
        "--key-file",
        k.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-plot",
    ];
    pa.extend_from_slice(&sets);
    let (mut p, addr) = plant(&pa);
    let mut ca = vec![
        "paper",
        "--key-file",
        k.to_str().unwrap(),
        "--impair",
        "loss=0.4",
    ];
    ca.extend_from_slice(&sets);
    let mut c = controller(addr, &ca);
    let (cc, pc) = (c.wait(60), p.wait(60));
    assert_eq!((pc, cc), (0, 0), "{}\n{}", p.stderr(), c.stderr());
    let s = summary(&out);
    eprintln!("{}", p.stderr());
    assert_eq!(s["diverged"], false);
    // As many samples as `etcoop run` of the same scenario (computed here, not stored).
    let r = reference(&dir, "paper", &["duration=4"]);
    let samples = u(&summary(&r), "/samples");
    assert_eq!(u(&s, "/samples"), samples);
    let e = s["metrics"]["max_error_after_window"].as_array().unwrap();
    eprintln!("max error after 2 s under loss 0.4 (real time): {e:?}");
    let e: Vec<f64> = e.iter().map(|v| v.as_f64().unwrap()).collect();
    // Stable: the object stays within centimetres of the reference (the ideal run: < 1 mm).
    assert!(e[0] < 0.05 && e[1] < 0.05 && e[2] < 0.2, "{e:?}");
    let d = &s["deployment"];
    let n = u(d, "/controller/transmissions");
    let ctrl = &d["controller"]["session_counters"];
    // The controller sent a torque datagram exactly when its trigger fired...
    assert_eq!(u(ctrl, "/sent_by_kind/torque"), n);
    assert_eq!(
        by_kind(ctrl, "/sent_by_kind/hold"),
        0,
        "no holds in real time"
    );
    // ...the impairer dropped some of them, and the rest reached the plant.
    let wire = u(ctrl, "/wire_by_kind/torque");
    let dropped = n - wire;
    assert!(
        dropped as f64 > 0.25 * n as f64 && (dropped as f64) < 0.55 * n as f64,
        "{dropped} of {n}"
    );
    assert_eq!(u(d, "/datagrams_on_wire/torque_received"), wire);
    // Those that came in time were applied at once; the late ones are deadline misses.
    let applied = u(&s, "/communication/applied");
    assert_eq!(applied + u(d, "/plant/deadline_misses"), wire);
    assert_eq!(u(&s, "/metrics/transmissions"), applied);
    // Timing figures are reported (not asserted).
    for k in [
        "latency_controller_to_plant",
        "round_trip",
        "pacing_lateness",
    ] {
        assert!(u(d, &format!("/plant/{k}/count")) > 0, "{k}");
    }
    assert_eq!(u(d, "/plant/pacing_lateness/count"), samples - 1);
    assert!(
        d["plant"]["latency_controller_to_plant"]["p99_s"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    assert!(
        d["controller"]["latency_plant_to_controller"]["p50_s"]
            .as_f64()
            .unwrap()
            > 0.0
    );
}

#[test]
fn ctrl_c_on_the_plant_writes_the_files_and_stops_the_controller() {
    let dir = scratch("ctrl-c");
    let k = key(&dir);
    let out = dir.join("plant");
    let (mut p, addr) = plant(&[
        "paper",
        "--key-file",
        k.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-plot",
        "--set",
        "duration=30",
    ]);
    let mut c = controller(
        addr,
        &[
            "paper",
            "--key-file",
            k.to_str().unwrap(),
            "--set",
            "duration=30",
        ],
    );
    std::thread::sleep(Duration::from_millis(1500));
    p.signal("-INT");
    let (pc, cc) = (p.wait(30), c.wait(30));
    assert_eq!(pc, 130, "{}", p.stderr());
    assert_eq!(cc, 4, "{}", c.stderr());
    let s = summary(&out);
    assert_eq!(s["deployment"]["outcome"], "interrupted");
    let n = u(&s, "/samples");
    assert!(n > 10 && n < 3001, "{n}");
    let csv = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    assert_eq!(csv.lines().count() as u64, n + 1);
    assert!(!csv.contains("NaN"));
}

#[test]
fn a_lost_controller_ends_the_run_with_exit_4_and_the_files_written() {
    let dir = scratch("lost");
    let k = key(&dir);
    let out = dir.join("plant");
    let (mut p, addr) = plant(&[
        "paper",
        "--key-file",
        k.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-plot",
        "--timeout",
        "0.5",
        "--set",
        "duration=30",
    ]);
    let mut c = controller(
        addr,
        &[
            "paper",
            "--key-file",
            k.to_str().unwrap(),
            "--set",
            "duration=30",
        ],
    );
    std::thread::sleep(Duration::from_millis(1000));
    c.signal("-KILL");
    let _ = c.wait(10);
    assert_eq!(p.wait(30), 4, "{}", p.stderr());
    assert!(p.stderr().contains("lost the controller"), "{}", p.stderr());
    let s = summary(&out);
    assert_eq!(s["deployment"]["outcome"], "lost-peer");
    assert_eq!(s["diverged"], false);
    assert!(u(&s, "/samples") > 10);
}

#[test]
fn a_lost_plant_and_an_interrupted_controller_give_exit_4_and_130() {
    let dir = scratch("lost-plant");
    let k = key(&dir);
    let ks = k.to_str().unwrap();
    // The plant dies: the controller gives up after its timeout.
    let (mut p, addr) = plant(&[
        "paper",
        "--key-file",
        ks,
        "--no-plot",
        "--out",
        dir.join("a").to_str().unwrap(),
        "--set",
        "duration=30",
    ]);
    let mut c = controller(
        addr,
        &[
            "paper",
            "--key-file",
            ks,
            "--timeout",
            "0.5",
            "--set",
            "duration=30",
        ],
    );
    std::thread::sleep(Duration::from_millis(1000));
    p.signal("-KILL");
    let _ = p.wait(10);
    assert_eq!(c.wait(30), 4, "{}", c.stderr());
    // The controller is interrupted: it says so, the plant stops the run (exit 4, files).
    let out = dir.join("b");
    let (mut p, addr) = plant(&[
        "paper",
        "--key-file",
        ks,
        "--no-plot",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "duration=30",
    ]);
    let mut c = controller(addr, &["paper", "--key-file", ks, "--set", "duration=30"]);
    std::thread::sleep(Duration::from_millis(1000));
    c.signal("-INT");
    assert_eq!(c.wait(30), 130, "{}", c.stderr());
    assert_eq!(p.wait(30), 4, "{}", p.stderr());
    let s = summary(&out);
    assert_eq!(s["deployment"]["outcome"], "peer-stopped");
}

#[test]
fn mismatched_scenario_wrong_key_and_loose_key_file_are_refused() {
    let dir = scratch("refused");
    let k = key(&dir);
    let ks = k.to_str().unwrap();
    let out = dir.join("plant");
    let (mut p, addr) = plant(&[
        "paper",
        "--key-file",
        ks,
        "--lockstep",
        "--wait",
        "3",
        "--out",
        out.to_str().unwrap(),
    ]);
    // Another scenario: refused by the plant, exit 2 with the reason.
    let o = Command::new(BIN)
        .args([
            "control",
            "paper",
            "--key-file",
            ks,
            "--lockstep",
            "--set",
            "duration=5",
        ])
        .args(["--connect", &addr.to_string()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("refused") && err.contains("fingerprint"),
        "{err}"
    );
    // Another mode: refused too.
    let o = Command::new(BIN)
        .args(["control", "paper", "--key-file", ks])
        .args(["--connect", &addr.to_string()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("lockstep"));
    // Another key: the plant drops every datagram; no plant answers (exit 4).
    let k2 = dir.join("key2");
    std::fs::write(&k2, format!("{}\n", "ab".repeat(32))).unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&k2, std::fs::Permissions::from_mode(0o600)).unwrap();
    }
    let o = Command::new(BIN)
        .args([
            "control",
            "paper",
            "--key-file",
            k2.to_str().unwrap(),
            "--lockstep",
            "--timeout",
            "0.5",
        ])
        .args(["--connect", &addr.to_string()])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(4),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // No controller came: the plant gives up after --wait, writes nothing.
    assert_eq!(p.wait(30), 4, "{}", p.stderr());
    assert!(!out.exists());
    // Loose permissions, bad content, bad --impair: exit 2 before anything runs.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&k2, std::fs::Permissions::from_mode(0o644)).unwrap();
        let o = Command::new(BIN)
            .args([
                "serve-plant",
                "paper",
                "--listen",
                "127.0.0.1:0",
                "--key-file",
                k2.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(
            err.contains("group or others") && err.contains("chmod 600"),
            "{err}"
        );
    }
    std::fs::write(&k2, "not a key").unwrap();
    let o = Command::new(BIN)
        .args([
            "control",
            "paper",
            "--connect",
            "127.0.0.1:9",
            "--key-file",
            k2.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let o = Command::new(BIN)
        .args([
            "control",
            "paper",
            "--connect",
            "127.0.0.1:9",
            "--key-file",
            ks,
            "--impair",
            "loss=2",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--impair") && err.contains("loss"), "{err}");
    // keygen never overwrites.
    let o = Command::new(BIN).args(["keygen", ks]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
}
