//! Issue 13 at the binary level: exit codes (2 input, 3 divergence, 1 output), nothing written
//! on an input error, no panic on a closed or full stdout, outputs renamed into place and stale
//! files of an earlier run removed, `scenarios --print`. (The mutation and fuzz tests run
//! in-process through the library; these are the few cases that need the binary.)
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn etcoop(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_etcoop"))
        .args(args)
        .output()
        .expect("the etcoop binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn scratch(name: &str) -> PathBuf {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("etcoop-hard-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|r| {
            r.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// Exit 2, one `error:` line naming `needle`, no panic, and `out` not created.
fn input_error(args: &[&str], out: &Path, needle: &str) {
    let o = etcoop(args);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
    assert!(!e.contains("panicked"), "{args:?}: {e}");
    assert_eq!(e.lines().count(), 1, "{args:?}: {e}");
    assert!(
        e.starts_with("error: ") && e.contains(needle),
        "{args:?}: {e}"
    );
    assert!(!out.exists(), "{args:?} wrote {}", out.display());
}

#[test]
fn input_errors_exit_2_before_anything_is_written() {
    let d = scratch("input");
    let out = d.join("out");
    let o = out.to_str().unwrap();
    for (set, needle) in [
        ("trigger.xi=\"abc\"", "trigger.xi"),
        ("network.loss_prob=0.9", "network.loss_prob"),
        ("reference.amplitude=nan", "reference.amplitude"),
        ("controller.delta=1e-320", "controller.delta"),
        ("controller={kind=\"none\"}", "trigger.kind"),
        ("controller.c3=1e308", "controller.c3"),
        ("plant_step=1e-320", "plant_step"),
        ("sample_time=7", "sample_time"),
        ("name=\"\"", "name"),
        // A table given as an array is an error at that field, not an assignment by position.
        ("sensors.noise=[0.01]", "sensors.noise"),
        ("plant=[0.0,0.0]", "`plant`"),
        ("kernels=[]", "`kernels`"),
        ("arms.0.grasp=[[0.0,0.0]]", "arms[0].grasp"),
        ("arms.0.links.2.inertia=0", "arms[0].links[2].inertia"),
        (
            "controller.adaptation.memory=0",
            "controller.adaptation.memory",
        ),
        ("reference.rate=0", "reference.rate"),
    ] {
        input_error(&["run", "paper", "--set", set, "--out", o], &out, needle);
    }
    for (args, needle) in [
        (vec!["--param", "trigger.xi=0:1:1e-300"], "limit"),
        (
            vec![
                "--param",
                "trigger.xi=0.1:0.2:0.1",
                "--seeds",
                "9223372036854775808",
            ],
            "--seeds",
        ),
        (
            vec![
                "--param",
                "trigger.xi=0.1:0.2:0.1",
                "--seeds",
                "4611686018427387905",
            ],
            "--seeds",
        ),
        (
            vec![
                "--param",
                "a=0:999:1",
                "--param",
                "b=0:999:1",
                "--param",
                "c=0:999:1",
            ],
            "grid points",
        ),
        (
            vec!["--param", "trigger.xi=0.1:0.2:0.1", "--jobs", "100000"],
            "--jobs",
        ),
        (
            vec!["--param", "network.loss_prob=0:2:0.5"],
            "network.loss_prob",
        ),
    ] {
        let mut a = vec!["sweep", "paper", "--seeds", "1", "--out", o];
        if args.contains(&"--seeds") {
            a.truncate(2);
            a.extend(["--out", o]);
        }
        a.extend(args);
        input_error(&a, &out, needle);
    }
    input_error(&["compare", "no-such", "--out", o], &out, "no-such");
    input_error(
        &["compare", "paper", "--set", "gravity=nan", "--out", o],
        &out,
        "gravity",
    );
    input_error(&["scenarios", "--print", "no-such"], &out, "no-such");
}

#[test]
fn syntax_errors_carry_a_message() {
    let d = scratch("syntax");
    let out = d.join("out");
    let o = out.to_str().unwrap();
    for (name, text, needle) in [
        (
            "cr.toml",
            "# c\rname = \"a\"\n",
            "cr.toml:1: a carriage return",
        ),
        (
            "ctl.toml",
            "# c\u{1}\nname = \"a\"\n",
            "ctl.toml:1: control character U+0001",
        ),
    ] {
        let f = d.join(name);
        std::fs::write(&f, text).unwrap();
        input_error(&["run", f.to_str().unwrap(), "--out", o], &out, needle);
    }
}

#[test]
fn a_kind_changed_by_set_runs_and_says_what_was_dropped() {
    let d = scratch("kind");
    let out = d.join("out");
    let o = out.to_str().unwrap();
    let sets = ["duration=0.05", "--set", "trigger.kind=\"tt\""];
    let mut args = vec!["run", "paper", "--no-plot", "--out", o, "--set"];
    args.extend(sets);
    let r = etcoop(&args);
    let e = stderr(&r);
    assert_eq!(r.status.code(), Some(0), "{e}");
    let notes: Vec<&str> = e.lines().filter(|l| l.starts_with("note: ")).collect();
    assert_eq!(notes.len(), 1, "{e}");
    assert!(notes[0].contains("`trigger.xi`"), "{e}");
    for set in ["controller.kind=\"ab\"", "network.kind=\"bernoulli\""] {
        let r = etcoop(&[
            "run",
            "paper",
            "--no-plot",
            "--out",
            o,
            "--set",
            "duration=0.05",
            "--set",
            set,
        ]);
        assert_eq!(r.status.code(), Some(0), "{set}: {}", stderr(&r));
    }
    // seed = -1 is a 64-bit seed like any other.
    let r = etcoop(&[
        "run",
        "paper",
        "--no-plot",
        "--out",
        o,
        "--set",
        "duration=0.05",
        "--set",
        "seed=-1",
    ]);
    assert_eq!(r.status.code(), Some(0), "{}", stderr(&r));
}

#[test]
fn stdout_errors_end_cleanly() {
    // A full device: exit 1 with a message, no panic.
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full");
    if let Ok(f) = full {
        for args in [&["export-urdf", "paper"][..], &["scenarios"][..]] {
            let o = Command::new(env!("CARGO_BIN_EXE_etcoop"))
                .args(args)
                .stdout(f.try_clone().unwrap())
                .output()
                .unwrap();
            let e = stderr(&o);
            assert_eq!(o.status.code(), Some(1), "{args:?}: {e}");
            assert!(!e.contains("panicked") && e.contains("stdout"), "{e}");
        }
    }
    // A closed pipe (`| head`): quiet success.
    let mut child = Command::new(env!("CARGO_BIN_EXE_etcoop"))
        .args(["scenarios", "--print", "paper"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(e.is_empty(), "{e}");
}

#[test]
fn print_gives_a_file_that_runs_like_the_builtin() {
    let o = etcoop(&["scenarios", "--print", "paper-passive"]);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.starts_with('#'), "comments kept");
    let d = scratch("print");
    let f = d.join("mine.toml");
    std::fs::write(&f, &text).unwrap();
    let (a, b) = (d.join("a"), d.join("b"));
    for (s, out) in [(f.to_str().unwrap(), &a), ("paper-passive", &b)] {
        let o = etcoop(&[
            "run",
            s,
            "--no-plot",
            "--no-wall-time",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert_eq!(
        std::fs::read(a.join("trace.csv")).unwrap(),
        std::fs::read(b.join("trace.csv")).unwrap()
    );
}

#[test]
fn outputs_are_renamed_into_place_and_stale_files_removed() {
    let d = scratch("stale");
    let o = d.to_str().unwrap();
    let r = etcoop(&["run", "paper-passive", "--out", o]);
    assert!(r.status.success(), "{}", stderr(&r));
    assert_eq!(files(&d), ["summary.json", "trace.csv", "trace.png"]);
    let r = etcoop(&["run", "paper-passive", "--no-plot", "--out", o]);
    assert!(r.status.success(), "{}", stderr(&r));
    assert_eq!(
        files(&d),
        ["summary.json", "trace.csv"],
        "stale trace.png left"
    );
    // A diverged run writes its (finite) files and exits 3.
    let r = etcoop(&[
        "run",
        "paper-passive",
        "--set",
        "gravity=1e4",
        "--no-plot",
        "--out",
        o,
    ]);
    assert_eq!(r.status.code(), Some(3), "{}", stderr(&r));
    assert_eq!(files(&d), ["summary.json", "trace.csv"]);
    // An output that cannot be written is exit 1 (not an input error), and leaves no
    // temporary file behind.
    let blocked = d.join("blocked");
    std::fs::create_dir_all(blocked.join("trace.csv")).unwrap();
    let r = etcoop(&[
        "run",
        "paper-passive",
        "--no-plot",
        "--out",
        blocked.to_str().unwrap(),
    ]);
    assert_eq!(r.status.code(), Some(1), "{}", stderr(&r));
    assert_eq!(files(&blocked), ["trace.csv"]);
}
