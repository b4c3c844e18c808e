//! Golden outputs: the SHA-256 of `trace.csv` and `summary.json` of every built-in scenario, as
//! `etcoop run NAME --no-wall-time` writes them, against `tests/golden/builtins.sha256`.
//!
//! The digest file is in `sha256sum` format (after its comment lines), so a CLI run can be
//! checked by hand: `etcoop run paper --no-wall-time --out out/paper`, then `cd out` and
//! `sha256sum --ignore-missing -c builtins.sha256`.
//!
//! **Re-bless** after an intended change of outputs (a new default, a new built-in, a fixed
//! bug): `ETCOOP_BLESS=1 cargo test -p etcoop-scenario --test golden` rewrites the file; commit
//! it with the change and say in the commit message why the outputs moved.
use sha2::{Digest, Sha256};
use std::fmt::Write as _;
use std::path::PathBuf;

fn digest_file() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden/builtins.sha256")
}

fn hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .fold(String::new(), |mut s, b| {
            let _ = write!(s, "{b:02x}");
            s
        })
}

/// `(path, sha256)` of the two files `etcoop run NAME --no-wall-time` writes.
fn outputs(name: &str) -> Vec<(String, String)> {
    let c = etcoop_scenario::load(name, &[]).expect("built-in loads");
    let (out, _) = c.run().expect("built-in starts");
    let mut csv = Vec::new();
    out.trace.write_csv(&mut csv).expect("in-memory CSV");
    vec![
        (format!("{name}/trace.csv"), hex(&csv)),
        (
            format!("{name}/summary.json"),
            hex(out.summary.to_json().as_bytes()),
        ),
    ]
}

#[test]
fn builtin_outputs_match_the_golden_digests() {
    let names = etcoop_scenario::builtins::names();
    // Runs are independent: two threads keep the test short on the CI's two cores.
    let half = names.len() / 2;
    let (a, b) = names.split_at(half);
    let run = |ns: &[&str]| ns.iter().flat_map(|n| outputs(n)).collect::<Vec<_>>();
    let (ra, rb) = std::thread::scope(|s| {
        let ha = s.spawn(|| run(a));
        let rb = run(b);
        (ha.join().expect("runs"), rb)
    });
    let got: Vec<(String, String)> = ra.into_iter().chain(rb).collect();
    if std::env::var_os("ETCOOP_BLESS").is_some() {
        let mut text = String::from(
            "# SHA-256 of `etcoop run NAME --no-wall-time` outputs of every built-in (sha256sum format).\n\
             # Checked by crates/etcoop-scenario/tests/golden.rs. Re-bless after an intended change:\n\
             #   ETCOOP_BLESS=1 cargo test -p etcoop-scenario --test golden\n",
        );
        for (p, h) in &got {
            let _ = writeln!(text, "{h}  {p}");
        }
        std::fs::write(digest_file(), text).expect("write the digest file");
        eprintln!(
            "blessed {} digests into {}",
            got.len(),
            digest_file().display()
        );
        return;
    }
    let text = std::fs::read_to_string(digest_file()).expect("digest file (bless to create it)");
    let want: Vec<(String, String)> = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let (h, p) = l.split_once("  ").expect("`HASH  PATH` lines");
            (p.to_string(), h.to_string())
        })
        .collect();
    let mut bad = Vec::new();
    for (p, h) in &got {
        match want.iter().find(|(wp, _)| wp == p) {
            Some((_, wh)) if wh == h => {}
            Some(_) => bad.push(format!("{p}: changed")),
            None => bad.push(format!("{p}: no golden digest (new built-in?)")),
        }
    }
    for (wp, _) in &want {
        if !got.iter().any(|(p, _)| p == wp) {
            bad.push(format!("{wp}: built-in gone"));
        }
    }
    assert!(
        bad.is_empty(),
        "outputs differ from tests/golden/builtins.sha256:\n  {}\n\
         If the change is intended, re-bless: ETCOOP_BLESS=1 cargo test -p etcoop-scenario --test golden",
        bad.join("\n  ")
    );
}
