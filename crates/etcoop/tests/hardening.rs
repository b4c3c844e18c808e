//! The binary level: exit codes (2 input, 3 divergence, 1 output), nothing written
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
    // A directory in place of an output file is refused before the run (exit 2), untouched.
    let blocked = d.join("blocked");
    std::fs::create_dir_all(blocked.join("trace.csv")).unwrap();
    let r = etcoop(&[
        "run",
        "paper-passive",
        "--no-plot",
        "--out",
        blocked.to_str().unwrap(),
    ]);
    assert_eq!(r.status.code(), Some(2), "{}", stderr(&r));
    assert!(stderr(&r).contains("trace.csv: is a directory"));
    assert_eq!(files(&blocked), ["trace.csv"]);
    // An output that cannot be written is exit 1 (not an input error): a directory that cannot
    // be created (under a regular file). A full disk: `keygen_is_atomic_…` below.
    let file = d.join("summary.json");
    let r = etcoop(&[
        "run",
        "paper-passive",
        "--no-plot",
        "--out",
        file.join("sub").to_str().unwrap(),
    ]);
    assert_eq!(r.status.code(), Some(1), "{}", stderr(&r));
    assert!(stderr(&r).starts_with("error: writing "), "{}", stderr(&r));
}

/// A character device of our own (`mknod`, as root) standing in for `/dev/full`, so that a
/// regression cannot replace the real one; `None` where device nodes cannot be made.
fn char_device(dir: &Path) -> Option<PathBuf> {
    let p = dir.join("full-device");
    let ok = Command::new("mknod")
        .arg(&p)
        .args(["c", "1", "7"])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    ok.then_some(p)
}

fn fifo(path: &Path) -> bool {
    Command::new("mkfifo")
        .arg(path)
        .status()
        .is_ok_and(|s| s.success())
}

/// Exit 2, one `error:` line naming `needle` and `what`.
fn refused(args: &[&str], needle: &str, what: &str) {
    let o = etcoop(args);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
    assert_eq!(e.lines().count(), 1, "{args:?}: {e}");
    assert!(
        e.starts_with("error: ") && e.contains(needle) && e.contains(what),
        "{args:?}: {e}"
    );
}

#[cfg(unix)]
#[test]
fn outputs_never_replace_what_is_not_a_regular_file() {
    use std::os::unix::fs::{symlink, FileTypeExt};
    let d = scratch("targets");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    // export-urdf --out: a symbolic link (to a file that must stay untouched), a directory, a
    // FIFO, a device.
    let victim = d.join("victim.txt");
    std::fs::write(&victim, "keep").unwrap();
    let link = d.join("link.urdf");
    symlink(&victim, &link).unwrap();
    refused(
        &["export-urdf", "paper", "--out", &s(&link)],
        &s(&link),
        "a symbolic link",
    );
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep");
    let dir = d.join("a-dir");
    std::fs::create_dir(&dir).unwrap();
    refused(
        &["export-urdf", "paper", "--out", &s(&dir)],
        &s(&dir),
        "a directory",
    );
    let f = d.join("fifo");
    if fifo(&f) {
        refused(&["export-urdf", "paper", "--out", &s(&f)], &s(&f), "a FIFO");
        assert!(std::fs::symlink_metadata(&f).unwrap().file_type().is_fifo());
    }
    if let Some(dev) = char_device(&d) {
        refused(
            &["export-urdf", "paper", "--out", &s(&dev)],
            &s(&dev),
            "a character device",
        );
        assert!(std::fs::symlink_metadata(&dev)
            .unwrap()
            .file_type()
            .is_char_device());
        // `run --out DEVICE`: not a directory.
        refused(
            &["run", "paper-passive", "--no-plot", "--out", &s(&dev)],
            &s(&dev),
            "not a directory",
        );
    }
    // No temporary file left beside them.
    assert!(
        files(&d).iter().all(|n| !n.contains(".tmp-")),
        "{:?}",
        files(&d)
    );
    // A regular file is replaced.
    let plain = d.join("plain.urdf");
    std::fs::write(&plain, "old").unwrap();
    let o = etcoop(&["export-urdf", "paper", "--out", &s(&plain)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read_to_string(&plain).unwrap().contains("<robot"));

    // A directory of outputs: a symbolic link or a directory in place of one of its files is
    // refused before the run starts, and nothing in the directory is written.
    let out = d.join("run");
    std::fs::create_dir(&out).unwrap();
    symlink(&victim, out.join("summary.json")).unwrap();
    refused(
        &["run", "paper-passive", "--no-plot", "--out", &s(&out)],
        "summary.json",
        "a symbolic link",
    );
    assert_eq!(files(&out), ["summary.json"]);
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep");
    // Even a file the run would only remove (a stale trace.png of a plotted run).
    std::fs::remove_file(out.join("summary.json")).unwrap();
    std::fs::create_dir(out.join("trace.png")).unwrap();
    refused(
        &["run", "paper-passive", "--no-plot", "--out", &s(&out)],
        "trace.png",
        "a directory",
    );
    assert_eq!(files(&out), ["trace.png"]);
    // `--out` a regular file.
    refused(
        &["run", "paper-passive", "--out", &s(&victim)],
        &s(&victim),
        "a regular file, not a directory",
    );
    // A symbolic link to a directory is a fine `--out DIR`.
    let real = d.join("real");
    std::fs::create_dir(&real).unwrap();
    symlink(&real, d.join("via-link")).unwrap();
    let o = etcoop(&[
        "run",
        "paper-passive",
        "--no-plot",
        "--out",
        &s(&d.join("via-link")),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(files(&real), ["summary.json", "trace.csv"]);

    // sweep: a symbolic link in place of sweep.csv.
    let sw = d.join("sweep");
    std::fs::create_dir(&sw).unwrap();
    symlink(&victim, sw.join("sweep.csv")).unwrap();
    refused(
        &[
            "sweep",
            "paper-passive",
            "--param",
            "gravity=9:10:1",
            "--seeds",
            "1",
            "--out",
            &s(&sw),
        ],
        "sweep.csv",
        "a symbolic link",
    );
    assert_eq!(files(&sw), ["sweep.csv"]);
    // compare: `runs` a symbolic link (its files would land elsewhere).
    let cmp = d.join("compare");
    std::fs::create_dir(&cmp).unwrap();
    symlink(&real, cmp.join("runs")).unwrap();
    refused(
        &["compare", "paper", "--out", &s(&cmp)],
        "runs",
        "a symbolic link",
    );
    assert_eq!(files(&cmp), ["runs"]);
    // keygen onto a symbolic link: refused, the link and its target untouched.
    refused(&["keygen", &s(&link)], &s(&link), "already exists");
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep");
}

#[cfg(unix)]
#[test]
fn every_read_is_bounded_whatever_the_file() {
    use std::io::Write as _;
    // /dev/zero is refused at the size limit, not read until memory runs out.
    refused(
        &["run", "/dev/zero"],
        "/dev/zero",
        "exceeds the limit of 1048576 bytes",
    );
    // 5 MB through a pipe (`<(…)`, /dev/stdin) is refused.
    let mut child = Command::new(env!("CARGO_BIN_EXE_etcoop"))
        .args(["run", "/dev/stdin", "--out", "/nonexistent/never"])
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || {
        let line = format!("{}\n", "#".repeat(999));
        for _ in 0..5000 {
            if stdin.write_all(line.as_bytes()).is_err() {
                break; // the reader stopped at the limit
            }
        }
    });
    let o = child.wait_with_output().unwrap();
    writer.join().unwrap();
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("/dev/stdin") && e.contains("exceeds the limit"),
        "{e}"
    );
    // A FIFO with a valid scenario still works (process substitution).
    let d = scratch("reads");
    let f = d.join("scenario.fifo");
    if fifo(&f) {
        let text = etcoop(&["scenarios", "--print", "paper-passive"]).stdout;
        let fw = f.clone();
        let w = std::thread::spawn(move || std::fs::write(&fw, text).unwrap());
        let out = d.join("out");
        let o = etcoop(&[
            "run",
            f.to_str().unwrap(),
            "--no-plot",
            "--out",
            out.to_str().unwrap(),
        ]);
        w.join().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        assert_eq!(files(&out), ["summary.json", "trace.csv"]);
    }
    // Not UTF-8: the file and line named.
    let bin = d.join("bin.toml");
    std::fs::write(&bin, b"name = \"a\"\n# \xff\xfe\n").unwrap();
    refused(&["run", bin.to_str().unwrap()], "bin.toml:2", "not UTF-8");
    // A directory as the scenario.
    refused(
        &["run", d.to_str().unwrap()],
        d.to_str().unwrap(),
        "not a readable file",
    );
    // Key files: bounded and regular only.
    let o = etcoop(&[
        "serve-plant",
        "paper-passive",
        "--listen",
        "127.0.0.1:0",
        "--key-file",
        "/dev/zero",
        "--out",
        d.join("plant").to_str().unwrap(),
    ]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("/dev/zero") && e.contains("not a regular file"),
        "{e}"
    );
}

/// Unmounts (and removes) a tmpfs mount point when dropped.
struct Mount(PathBuf);

impl Drop for Mount {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

#[cfg(unix)]
#[test]
fn keygen_is_atomic_and_a_full_disk_is_exit_1_with_nothing_left() {
    use std::os::unix::fs::PermissionsExt;
    let d = scratch("keygen");
    let k = d.join("k");
    let o = etcoop(&["keygen", k.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::metadata(&k).unwrap().permissions().mode() & 0o777,
        0o600
    );
    let text = std::fs::read_to_string(&k).unwrap();
    assert_eq!(text.len(), 65);
    assert!(etcoop_deploy::read_key_file(&k).is_ok());
    // Never overwrites (exit 2, input error), the key unchanged.
    refused(
        &["keygen", k.to_str().unwrap()],
        "already exists",
        "never overwritten",
    );
    assert_eq!(std::fs::read_to_string(&k).unwrap(), text);
    // A directory that does not exist: exit 1, nothing written.
    let o = etcoop(&["keygen", d.join("no/such/k").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    // A full disk: a 4 KiB tmpfs, filled. Skipped where mounting is not permitted.
    let m = d.join("tiny");
    std::fs::create_dir_all(&m).unwrap();
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=4k", "tmpfs"])
        .arg(&m)
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !mounted {
        eprintln!("skipped the full-disk case: cannot mount a tmpfs here");
        return;
    }
    let guard = Mount(m.clone());
    // Fill it: write until ENOSPC.
    let mut fill = std::fs::File::create(m.join("fill")).unwrap();
    let chunk = [0u8; 1024];
    while std::io::Write::write_all(&mut fill, &chunk).is_ok() {}
    drop(fill);
    // A run's files on the full disk: exit 1, no temporary file left.
    let o = etcoop(&[
        "run",
        "paper-passive",
        "--no-plot",
        "--out",
        m.join("run").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        files(&m.join("run")).iter().all(|n| !n.contains(".tmp-")),
        "{:?}",
        files(&m.join("run"))
    );
    let _ = std::fs::remove_dir_all(m.join("run"));
    let key = m.join("k");
    let o = etcoop(&["keygen", key.to_str().unwrap()]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.starts_with("error: writing ") && e.contains(key.to_str().unwrap()),
        "{e}"
    );
    assert_eq!(
        files(&m),
        ["fill"],
        "no key file, empty or not, no temporary file"
    );
    // Space again: the next keygen succeeds (nothing blocks it).
    std::fs::remove_file(m.join("fill")).unwrap();
    let o = etcoop(&["keygen", key.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(etcoop_deploy::read_key_file(&key).is_ok());
    drop(guard);
}

#[test]
fn dynamics_never_prints_a_non_finite_number() {
    let d = scratch("dynamics");
    let _ = d;
    for (args, needle) in [
        (
            vec![
                "dynamics",
                "paper",
                "--arm",
                "1",
                "--q",
                "1e308,1e308,1e308",
                "--json",
            ],
            "--q: joint 1",
        ),
        (
            vec![
                "dynamics",
                "paper",
                "--q",
                "0,0,0",
                "--qd",
                "1e200,0,0",
                "--json",
            ],
            "--qd: joint 1",
        ),
        (
            vec!["dynamics", "paper-3d", "--q", "0,0,0,0,1e308"],
            "--q: joint 5",
        ),
        (
            vec![
                "dynamics",
                "paper-3d",
                "--arm",
                "2",
                "--q",
                "0,0,0,0,0",
                "--qd",
                "0,-1e5,0,0,0",
            ],
            "--qd: joint 2",
        ),
    ] {
        refused(&args, needle, "out of range");
    }
    // Within the bounds: finite JSON, no null.
    let o = etcoop(&[
        "dynamics",
        "paper-3d",
        "--q",
        "1000,-1000,1000,-1000,1000",
        "--qd",
        "1e4,-1e4,1e4,-1e4,1e4",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(!text.contains("null") && !text.contains("NaN"), "{text}");
}
