//! # etcoop-fuzz
//!
//! Fuzzing on stable Rust (cargo-fuzz needs nightly): a mutational fuzzer whose engine is
//! proptest's [`TestRunner`]. Each execution takes a seed input (the target's built-in seeds
//! and the committed corpus under `corpus/<target>/`), applies a random list of mutations
//! (byte flips, insertions and deletions, dictionary tokens, interesting numbers, splices with
//! another seed, extra `--set` lines), and calls the target. A panic or a broken oracle is a
//! crash: proptest shrinks the mutation list to a minimal input, which is written to
//! `artifacts/<target>/`. A watchdog aborts the process, printing the input, when one
//! execution takes longer than [`HANG_SECS`].
//!
//! A target is one file in `src/targets/` plus one line in [`targets::ALL`]: a [`Target`] with
//! its name, seeds, dictionary and `run(&[u8]) -> Result<(), String>` (the oracle; panics are
//! caught). `cargo test -p etcoop-fuzz` runs every target briefly (`tests/short.rs`); the long
//! run is `cargo run --release -p etcoop-fuzz -- TARGET --execs 1000000` (docs/fuzzing.md).
#![warn(missing_docs)]

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestError, TestRng, TestRunner};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

pub mod targets;

/// One execution longer than this (s) is a hang: the watchdog prints the input and aborts.
pub const HANG_SECS: u64 = 20;

/// A fuzz target.
pub struct Target {
    /// Name (the corpus and artifact directories are named after it).
    pub name: &'static str,
    /// Built-in seed inputs (besides the committed corpus files).
    pub seeds: fn() -> Vec<Vec<u8>>,
    /// Tokens the mutator inserts.
    pub dictionary: &'static [&'static str],
    /// Run one input: `Err` for a broken oracle (a panic is caught as a crash too).
    pub run: fn(&[u8]) -> Result<Outcome, String>,
}

/// What a target did with an input that did not crash it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Rejected with a (well-formed) error.
    Rejected,
    /// Accepted (and the oracle's checks on the result held).
    Accepted,
}

/// Directory of the committed seed corpus of a target.
pub fn corpus_dir(target: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("corpus")
        .join(target)
}

/// Seeds of a target: its built-in seeds, then the corpus files in name order.
pub fn load_seeds(t: &Target) -> Vec<Vec<u8>> {
    let mut seeds = (t.seeds)();
    if let Ok(rd) = std::fs::read_dir(corpus_dir(t.name)) {
        let mut files: Vec<PathBuf> = rd.filter_map(|e| e.ok()).map(|e| e.path()).collect();
        files.sort();
        for f in files {
            if let Ok(b) = std::fs::read(&f) {
                seeds.push(b);
            }
        }
    }
    if seeds.is_empty() {
        seeds.push(Vec::new());
    }
    seeds
}

/// Numbers that break naive code.
pub const INTERESTING: &[&str] = &[
    "0",
    "-0.0",
    "1",
    "-1",
    "nan",
    "-nan",
    "inf",
    "-inf",
    "+inf",
    "1e300",
    "-1e300",
    "1e-320",
    "5e-324",
    "1e12",
    "1e13",
    "1e-15",
    "1e-16",
    "9223372036854775807",
    "-9223372036854775808",
    "4294967296",
    "18446744073709551616",
    "0.5",
    "3.141592653589793",
    "1e308",
    "0x10",
    "1_000",
];

/// One mutation (fields are reduced modulo the input's size when applied).
#[derive(Clone, Debug)]
pub enum Op {
    /// Flip bits of one byte.
    Flip(usize, u8),
    /// Insert one byte.
    Insert(usize, u8),
    /// Delete up to `n` bytes.
    Delete(usize, usize),
    /// Duplicate up to `n` bytes at the position.
    Duplicate(usize, usize),
    /// Insert dictionary token `k`.
    Token(usize, usize),
    /// Replace the number at or after the position by interesting number `k`.
    Number(usize, usize),
    /// Replace the tail from the position by the tail of seed `k` from its position `p`.
    Splice(usize, usize, usize),
    /// Append a line (dictionary token `k` followed by interesting number `m`).
    Line(usize, usize),
}

fn op() -> impl Strategy<Value = Op> {
    let pos = any::<usize>();
    prop_oneof![
        1 => (pos, any::<u8>()).prop_map(|(p, b)| Op::Flip(p, b | 1)),
        1 => (pos, any::<u8>()).prop_map(|(p, b)| Op::Insert(p, b)),
        1 => (pos, 1usize..16).prop_map(|(p, n)| Op::Delete(p, n)),
        1 => (pos, 1usize..64).prop_map(|(p, n)| Op::Duplicate(p, n)),
        3 => (pos, any::<usize>()).prop_map(|(p, k)| Op::Token(p, k)),
        3 => (pos, any::<usize>()).prop_map(|(p, k)| Op::Number(p, k)),
        1 => (pos, any::<usize>(), any::<usize>()).prop_map(|(p, k, q)| Op::Splice(p, k, q)),
        2 => (any::<usize>(), any::<usize>()).prop_map(|(k, m)| Op::Line(k, m)),
    ]
}

fn is_num_byte(b: u8) -> bool {
    b.is_ascii_digit() || matches!(b, b'.' | b'-' | b'+' | b'e' | b'E' | b'_')
}

/// Apply `ops` to `seed`.
pub fn mutate(seed: &[u8], ops: &[Op], seeds: &[Vec<u8>], dictionary: &[&str]) -> Vec<u8> {
    let mut v = seed.to_vec();
    let at = |p: usize, len: usize| if len == 0 { 0 } else { p % (len + 1) };
    for o in ops {
        let len = v.len();
        match *o {
            Op::Flip(p, b) if len > 0 => v[p % len] ^= b,
            Op::Flip(..) => {}
            Op::Insert(p, b) => v.insert(at(p, len), b),
            Op::Delete(p, n) if len > 0 => {
                let s = p % len;
                v.drain(s..(s + n).min(len));
            }
            Op::Delete(..) => {}
            Op::Duplicate(p, n) if len > 0 => {
                let s = p % len;
                let chunk: Vec<u8> = v[s..(s + n).min(len)].to_vec();
                let i = s + chunk.len();
                v.splice(i..i, chunk);
            }
            Op::Duplicate(..) => {}
            Op::Token(p, k) if !dictionary.is_empty() => {
                let t = dictionary[k % dictionary.len()].as_bytes();
                let i = at(p, len);
                v.splice(i..i, t.iter().copied());
            }
            Op::Token(..) => {}
            Op::Number(p, k) => {
                let n = INTERESTING[k % INTERESTING.len()].as_bytes();
                let mut s = at(p, len);
                while s < len && !v[s].is_ascii_digit() {
                    s += 1;
                }
                while s > 0 && is_num_byte(v[s - 1]) {
                    s -= 1;
                }
                let mut e = s;
                while e < len && is_num_byte(v[e]) {
                    e += 1;
                }
                v.splice(s..e, n.iter().copied());
            }
            Op::Splice(p, k, q) => {
                let other = &seeds[k % seeds.len()];
                let from = if other.is_empty() { 0 } else { q % other.len() };
                v.truncate(at(p, len));
                v.extend_from_slice(&other[from..]);
            }
            Op::Line(k, m) => {
                v.push(b'\n');
                if !dictionary.is_empty() {
                    v.extend_from_slice(dictionary[k % dictionary.len()].as_bytes());
                }
                v.extend_from_slice(INTERESTING[m % INTERESTING.len()].as_bytes());
            }
        }
        // Keep inputs bounded (the mutator could otherwise grow them without end).
        v.truncate(1 << 16);
    }
    v
}

/// The strategy of a target: a mutated seed (7 in 8) or arbitrary bytes (1 in 8).
pub fn inputs(
    seeds: Arc<Vec<Vec<u8>>>,
    dictionary: &'static [&'static str],
) -> BoxedStrategy<Vec<u8>> {
    let n = seeds.len();
    let mutated = (0..n, proptest::collection::vec(op(), 0..8))
        .prop_map(move |(i, ops)| mutate(&seeds[i], &ops, &seeds, dictionary));
    prop_oneof![
        7 => mutated,
        1 => proptest::collection::vec(any::<u8>(), 0..256),
    ]
    .boxed()
}

/// Outcome of a fuzz run.
#[derive(Clone, Debug)]
pub struct Report {
    /// Target name.
    pub target: String,
    /// Executions (inputs run, shrinking steps excluded).
    pub execs: u64,
    /// Wall time, s.
    pub seconds: f64,
    /// Inputs that panicked or broke the oracle (0 or 1: the run stops at the first).
    pub crashes: u64,
    /// Inputs the target accepted (the rest were rejected with an error).
    pub accepted: u64,
    /// Seeds the run started from.
    pub seeds: usize,
    /// The minimal crashing input and why, if any.
    pub crash: Option<(Vec<u8>, String)>,
}

/// Run `t` for `execs` executions from RNG seed `seed`. Panics inside the target are caught
/// (and silenced); a crash stops the run after shrinking.
pub fn fuzz(t: &Target, execs: u32, seed: u64) -> Report {
    let seeds = Arc::new(load_seeds(t));
    let n_seeds = seeds.len();
    let strategy = inputs(seeds, t.dictionary);
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(&seed.to_le_bytes());
    let config = Config {
        cases: execs,
        failure_persistence: None,
        max_shrink_iters: 2048,
        max_global_rejects: u32::MAX,
        ..Config::default()
    };
    let mut runner =
        TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &key));
    let count = AtomicU64::new(0);
    let accepted = AtomicU64::new(0);
    let shrinking = AtomicBool::new(false);
    let current: Arc<Mutex<Vec<u8>>> = Arc::new(Mutex::new(Vec::new()));
    let started = Arc::new(AtomicU64::new(0));
    let stop = Arc::new(AtomicBool::new(false));
    let t0 = Instant::now();
    let watchdog = {
        let (current, started, stop) = (current.clone(), started.clone(), stop.clone());
        let name = t.name;
        std::thread::spawn(move || {
            while !stop.load(Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(200));
                let s = started.load(Ordering::Relaxed);
                let now = t0.elapsed().as_millis() as u64;
                if s > 0 && now.saturating_sub(s) > HANG_SECS * 1000 {
                    let input = current.lock().map(|c| c.clone()).unwrap_or_default();
                    eprintln!(
                        "etcoop-fuzz {name}: HANG (> {HANG_SECS} s) on input {:?}",
                        String::from_utf8_lossy(&input)
                    );
                    std::process::abort();
                }
            }
        })
    };
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let result = runner.run(&strategy, |input| {
        if !shrinking.load(Ordering::Relaxed) {
            count.fetch_add(1, Ordering::Relaxed);
        }
        if let Ok(mut c) = current.lock() {
            c.clone_from(&input);
        }
        started.store(t0.elapsed().as_millis().max(1) as u64, Ordering::Relaxed);
        let r = std::panic::catch_unwind(|| (t.run)(&input));
        started.store(0, Ordering::Relaxed);
        match r {
            Ok(Ok(o)) => {
                if o == Outcome::Accepted && !shrinking.load(Ordering::Relaxed) {
                    accepted.fetch_add(1, Ordering::Relaxed);
                }
                Ok(())
            }
            Ok(Err(m)) => {
                shrinking.store(true, Ordering::Relaxed);
                Err(TestCaseError::fail(format!("oracle: {m}")))
            }
            Err(p) => {
                shrinking.store(true, Ordering::Relaxed);
                let m = p
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| p.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "panic".into());
                Err(TestCaseError::fail(format!("panic: {m}")))
            }
        }
    });
    std::panic::set_hook(hook);
    stop.store(true, Ordering::Relaxed);
    let _ = watchdog.join();
    let crash = match result {
        Ok(()) => None,
        Err(TestError::Fail(why, input)) => Some((input, why.to_string())),
        Err(TestError::Abort(why)) => Some((Vec::new(), format!("aborted: {why}"))),
    };
    Report {
        target: t.name.to_string(),
        execs: count.load(Ordering::Relaxed),
        seconds: t0.elapsed().as_secs_f64(),
        crashes: u64::from(crash.is_some()),
        accepted: accepted.load(Ordering::Relaxed),
        seeds: n_seeds,
        crash,
    }
}

/// Write a crashing input to `artifacts/<target>/crash-<hash>`; returns the path.
pub fn save_artifact(target: &str, input: &[u8]) -> std::io::Result<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("artifacts")
        .join(target);
    std::fs::create_dir_all(&dir)?;
    let h = input.iter().fold(0xcbf29ce484222325u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x100000001b3)
    });
    let p = dir.join(format!("crash-{h:016x}"));
    std::fs::write(&p, input)?;
    Ok(p)
}
