//! A corpus of bad inputs, generated deterministically here: malformed `--set` values for every
//! field of the built-in scenarios (wrong types, NaN/inf, out-of-range magnitudes, arrays and
//! tables in place of scalars, tables in place of sections, unknown fields), malformed scenario
//! files (duplicate keys, odd bytes, invalid UTF-8, a BOM, CRLF, long strings, deep nesting, the
//! size limit), odd files (empty, a directory, a FIFO, devices, symbolic links), and bad
//! arguments of every subcommand.
//!
//! The oracle of each case: the documented exit code (2 for bad input, 1 for an output that
//! cannot be written), no panic, done within 20 s, stderr one `error: …` line naming the field or
//! the file (and the line), and nothing written to `--out`. A case the documentation says is
//! valid is instead checked to load. Cases the scenario loader is expected to reject are first
//! tried in-process (`etcoop_scenario::load`), so that a wrongly accepted one costs no run.
//!
//! `KNOWN_FAILING` lists cases that fail for reasons outside the command line's own checks; they
//! are run and their outcome printed, not asserted. Everything else must pass.
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Longest a case may take.
const HANG: Duration = Duration::from_secs(20);

/// Cases (by name prefix) known to fail for reasons outside the command line's own checks (the
/// scenario loader's rules); printed, not asserted.
const KNOWN_FAILING: &[&str] = &[];

#[derive(Clone, Default)]
struct Case {
    name: String,
    args: Vec<String>,
    /// Expected exit code.
    code: i32,
    /// The error must contain one of these (any).
    needles: Vec<String>,
    /// Must not exist afterwards.
    out: Option<PathBuf>,
    /// Bytes on stdin.
    stdin: Option<Vec<u8>>,
    /// A FIFO to feed with these bytes while the case runs.
    feed: Option<(PathBuf, Vec<u8>)>,
    /// In-process: `load(base, sets)` must fail (else the case fails without spawning).
    load: Option<(String, Vec<String>)>,
    /// The case is valid per the docs: `load(base, sets)` must succeed (no spawn).
    valid: bool,
}

fn s(x: impl AsRef<str>) -> String {
    x.as_ref().to_string()
}

/// `arms.0.links.1.mass` → both spellings an error may use: itself and `arms[0].links[1].mass`.
fn field_forms(path: &str) -> Vec<String> {
    let mut b = String::new();
    for seg in path.split('.') {
        if !seg.is_empty() && seg.bytes().all(|c| c.is_ascii_digit()) {
            b.push_str(&format!("[{seg}]"));
        } else {
            if !b.is_empty() {
                b.push('.');
            }
            b.push_str(seg);
        }
    }
    vec![path.to_string(), b]
}

/// Leaves of a TOML value: (dotted path, value).
fn leaves(v: &toml::Value, path: &str, out: &mut Vec<(String, toml::Value)>) {
    let join = |k: &str| {
        if path.is_empty() {
            k.to_string()
        } else {
            format!("{path}.{k}")
        }
    };
    match v {
        toml::Value::Table(t) => {
            if !path.is_empty() {
                out.push((path.to_string(), v.clone()));
            }
            for (k, x) in t {
                leaves(x, &join(k), out);
            }
        }
        toml::Value::Array(a) => {
            out.push((path.to_string(), v.clone()));
            for (i, x) in a.iter().enumerate() {
                leaves(x, &join(&i.to_string()), out);
            }
        }
        _ => out.push((path.to_string(), v.clone())),
    }
}

fn builtin_text(name: &str) -> String {
    etcoop_scenario::builtins::BUILTINS
        .iter()
        .find(|b| b.0 == name)
        .unwrap()
        .2
        .to_string()
}

struct Gen {
    cases: Vec<Case>,
    dir: PathBuf,
    n: usize,
}

impl Gen {
    fn out(&mut self) -> PathBuf {
        self.n += 1;
        self.dir.join(format!("out-{}", self.n))
    }

    /// `run BASE --set SET` rejected with a message naming `field`.
    fn set(&mut self, name: String, base: &str, set: &str, needles: Vec<String>) {
        let out = self.out();
        self.cases.push(Case {
            name,
            args: vec![
                s("run"),
                s(base),
                s("--set"),
                s(set),
                s("--no-plot"),
                s("--out"),
                s(out.to_str().unwrap()),
            ],
            code: 2,
            needles,
            out: Some(out),
            load: Some((s(base), vec![s(set)])),
            ..Default::default()
        });
    }

    /// `run FILE` (written into the scratch directory) rejected naming `needles`.
    fn file(&mut self, name: &str, bytes: &[u8], needles: &[&str]) {
        let p = self.dir.join(format!("{name}.toml"));
        std::fs::write(&p, bytes).unwrap();
        let out = self.out();
        let ps = s(p.to_str().unwrap());
        self.cases.push(Case {
            name: format!("file/{name}"),
            args: vec![
                s("run"),
                ps.clone(),
                s("--no-plot"),
                s("--out"),
                s(out.to_str().unwrap()),
            ],
            code: 2,
            needles: needles.iter().map(|n| n.replace("FILE", &ps)).collect(),
            out: Some(out),
            load: Some((ps, vec![])),
            ..Default::default()
        });
    }

    /// A `--set` the docs say is valid: it must load.
    fn valid_set(&mut self, base: &str, set: &str) {
        self.cases.push(Case {
            name: format!("valid/{base}/{set}"),
            load: Some((s(base), vec![s(set)])),
            valid: true,
            ..Default::default()
        });
    }

    /// A file the docs say is valid: it must load.
    fn valid_file(&mut self, name: &str, bytes: &[u8]) {
        let p = self.dir.join(format!("{name}.toml"));
        std::fs::write(&p, bytes).unwrap();
        self.cases.push(Case {
            name: format!("valid/{name}"),
            load: Some((s(p.to_str().unwrap()), vec![])),
            valid: true,
            ..Default::default()
        });
    }

    /// Any command line: exit `code`, the error naming one of `needles`; `out` must stay absent.
    fn cli(&mut self, name: &str, args: &[&str], code: i32, needles: &[&str], out: Option<&Path>) {
        self.cases.push(Case {
            name: format!("cli/{name}"),
            args: args.iter().map(s).collect(),
            code,
            needles: needles.iter().map(s).collect(),
            out: out.map(Path::to_path_buf),
            ..Default::default()
        });
    }
}

/// Bad values for every leaf of the built-ins.
fn set_matrix(g: &mut Gen) {
    let mut seen = std::collections::HashSet::new();
    for base in ["paper", "paper-3d", "paper-truetime", "paper-wlan"] {
        let v: toml::Value = toml::from_str(&builtin_text(base)).unwrap();
        let mut ls = Vec::new();
        leaves(&v, "", &mut ls);
        for (path, value) in ls {
            // Arms: the first one's fields only (the others repeat them); 3-D presets expand
            // into fields the file does not list.
            if path.starts_with("arms.1") || !seen.insert(path.clone()) {
                continue;
            }
            let f = field_forms(&path);
            let last = path.rsplit('.').next().unwrap();
            let bad: Vec<String> = match &value {
                toml::Value::Integer(_) | toml::Value::Float(_) => [
                    "\"abc\"", "nan", "inf", "-inf", "1e308", "-1e13", "1e-320", "true", "[1.0]",
                    "{x=1}",
                ]
                .iter()
                .map(s)
                .collect(),
                toml::Value::String(_) => {
                    let mut b = vec![s("123"), s("[\"a\"]"), format!("\"{}\"", "x".repeat(5000))];
                    if last == "kind" || last == "engine" || last == "integrator" {
                        b.push(s("\"no-such-kind\""));
                        b.push(s("\"\""));
                    }
                    if last == "name" {
                        // An empty arm name is the default `arm<i>` (docs/scenarios.md); the
                        // scenario's own name must not be empty.
                        if path == "name" {
                            b.push(s("\"\""));
                        }
                        b.push(s("\"a\\u0007b\""));
                        b.push(format!("\"{}\"", "n".repeat(129)));
                    }
                    b
                }
                toml::Value::Boolean(_) => vec![s("1"), s("\"yes\""), s("nan")],
                toml::Value::Array(a) => {
                    let mut b = vec![s("\"abc\""), s("7")];
                    if a.iter().all(|x| x.is_float() || x.is_integer()) && !a.is_empty() {
                        b.push(s("[\"a\"]"));
                        b.push(s("[nan]"));
                    }
                    b
                }
                toml::Value::Table(_) => {
                    // `arms.0` is a table in an array; sections and sub-tables.
                    let mut b = vec![s("5"), s("\"x\"")];
                    g.set(
                        format!("set/{base}/{path}.no_such_field"),
                        base,
                        &format!("{path}.no_such_field=1"),
                        vec![s("no_such_field")],
                    );
                    b.push(s("[0.0]"));
                    b.push(s("[]"));
                    b
                }
                toml::Value::Datetime(_) => vec![],
            };
            for x in bad {
                let short: String = x.chars().take(24).collect();
                g.set(
                    format!("set/{base}/{path}={short}"),
                    base,
                    &format!("{path}={x}"),
                    f.clone(),
                );
            }
        }
        // An unknown top-level field.
        g.set(
            format!("set/{base}/no_such_top=1"),
            base,
            "no_such_top=1",
            vec![s("no_such_top")],
        );
    }
}

/// Range errors the documentation states (docs/scenarios.md, docs/cli.md "Limits").
fn documented_ranges(g: &mut Gen) {
    for (base, set, field) in [
        ("paper", "gravity=-1", "gravity"),
        ("paper", "duration=0", "duration"),
        ("paper", "duration=-1", "duration"),
        ("paper", "sample_time=0", "sample_time"),
        ("paper", "sample_time=-0.01", "sample_time"),
        ("paper", "sample_time=7", "sample_time"),
        ("paper", "duration=6.285", "duration"),
        ("paper", "duration=1e7", "duration"),
        ("paper", "plant_step=0", "plant_step"),
        ("paper", "plant_step=0.02", "plant_step"),
        ("paper", "plant_step=1e-9", "plant_step"),
        ("paper", "seed=1.5", "seed"),
        ("paper", "seed=\"1\"", "seed"),
        (
            "paper",
            "trigger_evaluation=\"sometimes\"",
            "trigger_evaluation",
        ),
        ("paper", "trigger_reference=\"both\"", "trigger_reference"),
        (
            "paper",
            "plant.max_constraint_error=0",
            "plant.max_constraint_error",
        ),
        (
            "paper",
            "plant.max_object_excursion=-1",
            "plant.max_object_excursion",
        ),
        ("paper", "plant.max_joint_speed=0", "plant.max_joint_speed"),
        ("paper", "plant.min_sigma=-1", "plant.min_sigma"),
        ("paper", "plant.baumgarte_kp=-1", "plant.baumgarte_kp"),
        ("paper", "plant.baumgarte_kd=-1", "plant.baumgarte_kd"),
        ("paper", "plant.engine=\"rapier\"", "plant.engine"),
        ("paper", "plant.integrator=\"euler\"", "plant.integrator"),
        ("paper", "plant.tolerance=1", "plant.tolerance"),
        ("paper", "object.mass=0", "object.mass"),
        ("paper", "object.mass=-1", "object.mass"),
        ("paper", "object.inertia=0", "object.inertia"),
        (
            "paper",
            "arms.0.links.0.length=0",
            "arms[0].links[0].length",
        ),
        ("paper", "arms.0.links.1.mass=-1", "arms[0].links[1].mass"),
        ("paper", "arms.0.links.1.mass=0", "arms[0].links[1].mass"),
        (
            "paper",
            "arms.0.links.0.rotor_inertia=-1",
            "arms[0].links[0].rotor_inertia",
        ),
        (
            "paper",
            "arms.0.links.0.friction=-1",
            "arms[0].links[0].friction",
        ),
        (
            "paper",
            "arms.0.links.0.coulomb=-1",
            "arms[0].links[0].coulomb",
        ),
        ("paper", "arms.5.name=\"x\"", "arms"),
        ("paper", "arms=[]", "arms"),
        ("paper", "network.loss_prob=1.5", "network.loss_prob"),
        ("paper", "network.loss_prob=-0.1", "network.loss_prob"),
        ("paper", "trigger.xi=0", "trigger.xi"),
        ("paper", "trigger.xi=1", "trigger.xi"),
        ("paper", "trigger.xi=1.5", "trigger.xi"),
        ("paper", "trigger.epsilon=-1", "trigger.epsilon"),
        ("paper", "controller.kind=\"no-such\"", "controller"),
        ("paper", "trigger.kind=\"no-such\"", "trigger"),
        ("paper", "network.kind=\"no-such\"", "network"),
        ("paper", "disturbance.kind=\"no-such\"", "disturbance"),
        ("paper", "sensors.noise.q=-1", "sensors.noise.q"),
        ("paper", "sensors.noise.qd=-0.1", "sensors.noise.qd"),
        ("paper", "name=\"\"", "name"),
        (
            "paper-wlan",
            "network.interferers.0.bits=-1",
            "network.interferers[0].bits",
        ),
        (
            "paper-truetime",
            "kernels.controller.exec.value=-1",
            "kernels.controller",
        ),
        ("paper-3d", "plant.rapier.dt=0.01", "plant.rapier"),
        ("paper-3d", "plant.rapier.dt=0", "plant.rapier"),
        ("paper-3d", "object.mass=0", "object.mass"),
        (
            "paper",
            "arms.0.links.2.inertia=0",
            "arms[0].links[2].inertia",
        ),
        (
            "paper",
            "controller.adaptation.memory=0",
            "controller.adaptation.memory",
        ),
        ("paper", "reference.rate=0", "reference.rate"),
        ("paper-3d", "arms.0.links=[]", "arms[0].links"),
    ] {
        g.set(format!("range/{base}/{set}"), base, set, field_forms(field));
    }
    // `--set` syntax.
    for (set, needle) in [
        ("gravity", "--set"),
        ("=1", "--set"),
        ("gravity=", "gravity"),
        ("gravity==1", "gravity"),
        ("a..b=1", "field `a`"),
        (".gravity=1", "(top level)"),
        ("gravity.=1", "--set"),
        ("gravity=1 2", "gravity"),
        ("gravity=[1,", "gravity"),
        ("gravity={", "gravity"),
        ("gravity=\"unterminated", "gravity"),
        ("arms.x.name=\"a\"", "arms"),
        ("arms.99999999999999999999.name=\"a\"", "arms"),
        ("arms.-1.name=\"a\"", "arms"),
    ] {
        g.set(format!("setsyntax/{set}"), "paper", set, vec![s(needle)]);
    }
    // docs/cli.md: `seed` may be any 64-bit value.
    for set in [
        "seed=-1",
        "seed=0",
        "seed=9223372036854775807",
        "seed=-9223372036854775808",
    ] {
        g.valid_set("paper", set);
    }
    let deep = format!("gravity={}{}", "[".repeat(200), "]".repeat(200));
    g.set(
        s("setsyntax/deep-array"),
        "paper",
        &deep,
        vec![s("gravity")],
    );
    let long_key = vec!["a"; 40].join(".") + "=1";
    g.set(
        s("setsyntax/40-segments"),
        "paper",
        &long_key,
        vec![s("limit")],
    );
}

/// Malformed scenario files, derived from the built-in `paper` source.
fn files(g: &mut Gen) {
    let paper = builtin_text("paper");
    let lines: Vec<&str> = paper.lines().collect();
    let at = |needle: &str| lines.iter().position(|l| l.starts_with(needle)).unwrap();
    let with_line = |i: usize, new: &str| {
        let mut l: Vec<String> = lines.iter().map(s).collect();
        l[i] = new.to_string();
        l.join("\n") + "\n"
    };
    let name_line = at("name");
    // Duplicate keys, at several places.
    let dup = format!("{paper}\nname = \"again\"\n");
    g.file("dup-top", dup.as_bytes(), &["FILE:", "name"]);
    let mut l: Vec<String> = lines.iter().map(s).collect();
    l.insert(name_line + 1, s("name = \"twice\""));
    g.file("dup-adjacent", (l.join("\n") + "\n").as_bytes(), &["FILE:"]);
    let c = at("[controller]");
    let mut l: Vec<String> = lines.iter().map(s).collect();
    l.insert(c + 1, s("kind = \"none\""));
    l.insert(c + 1, s("kind = \"none\""));
    g.file("dup-in-table", (l.join("\n") + "\n").as_bytes(), &["FILE:"]);
    g.file(
        "dup-table",
        format!("{paper}\n[controller]\nkind = \"none\"\n").as_bytes(),
        &["FILE:", "controller"],
    );
    // Odd bytes in each place: a comment, a string, a key, a value; the error names the line.
    for (tag, b) in [
        ("nul", "\u{0}"),
        ("soh", "\u{1}"),
        ("esc", "\u{1b}"),
        ("del", "\u{7f}"),
        ("cr", "\r"),
        ("vt", "\u{b}"),
        ("ff", "\u{c}"),
    ] {
        let line = name_line + 1;
        g.file(
            &format!("byte-{tag}-comment"),
            with_line(name_line, &format!("name = \"x\" # a{b}b")).as_bytes(),
            &[&format!("FILE:{}", line)],
        );
        g.file(
            &format!("byte-{tag}-key"),
            with_line(name_line, &format!("na{b}me = \"x\"")).as_bytes(),
            &[&format!("FILE:{}", line)],
        );
        g.file(
            &format!("byte-{tag}-value"),
            with_line(name_line, &format!("name = {b}\"x\"")).as_bytes(),
            &[&format!("FILE:{}", line)],
        );
    }
    // A carriage return or a control character in a comment: the message says what is wrong.
    g.file("cr-in-comment", b"# c\rname = \"a\"\n", &["FILE:1: "]);
    g.file("soh-in-comment", b"# c\x01\nname = \"a\"\n", &["FILE:1: "]);
    // Invalid UTF-8 at several lines.
    for (i, bad) in [
        &b"\xff"[..],
        b"\xc3\x28",
        b"\xe2\x82",
        b"\xf0\x28\x8c\xbc",
        b"\xed\xa0\x80",
    ]
    .iter()
    .enumerate()
    {
        for line in [0, name_line, lines.len() / 2] {
            let mut bytes = Vec::new();
            for (k, l) in lines.iter().enumerate() {
                bytes.extend_from_slice(l.as_bytes());
                if k == line {
                    bytes.extend_from_slice(b" # ");
                    bytes.extend_from_slice(bad);
                }
                bytes.push(b'\n');
            }
            g.file(
                &format!("utf8-{i}-line{}", line + 1),
                &bytes,
                &[&format!("FILE:{}", line + 1)],
            );
        }
    }
    // Syntax errors at many lines: garbage appended to a line.
    let code_lines: Vec<usize> = (0..lines.len())
        .filter(|&i| {
            let t = lines[i].trim();
            !t.is_empty() && !t.starts_with('#') && !t.contains('#')
        })
        .collect();
    for (k, &line) in code_lines
        .iter()
        .step_by((code_lines.len() / 40).max(1))
        .enumerate()
    {
        let text = with_line(line, &format!("{} = = ]", lines[line]));
        g.file(
            &format!("syntax-{k}"),
            text.as_bytes(),
            &[&format!("FILE:{}", line + 1)],
        );
    }
    // Truncated in the middle of a table header and of a string.
    let cut = paper.find("[controller]").unwrap() + 5;
    g.file("cut-header", &paper.as_bytes()[..cut], &["FILE:"]);
    let cut = paper.find("name = \"").unwrap() + 9;
    g.file("cut-string", &paper.as_bytes()[..cut], &["FILE:"]);
    // Structure.
    g.file("empty", b"", &["FILE", "name|duration|missing"]);
    g.file("only-comment", b"# nothing\n", &["FILE"]);
    g.file(
        "no-arms",
        with_line(name_line, "name = \"x\"\narms = 5").as_bytes(),
        &["arms"],
    );
    g.file(
        "long-name",
        with_line(name_line, &format!("name = \"{}\"", "x".repeat(5000))).as_bytes(),
        &["name"],
    );
    // Valid: a 200 kB comment line (a line has no limit of its own).
    g.valid_file(
        "long-comment-line",
        with_line(
            name_line,
            &format!("name = \"x\" # {}", "#".repeat(200_000)),
        )
        .as_bytes(),
    );
    g.file(
        "huge-integer",
        with_line(
            name_line,
            &format!("name = \"x\"\nseed = 1{}", "0".repeat(400)),
        )
        .as_bytes(),
        &["FILE:"],
    );
    g.file(
        "deep-array",
        with_line(
            name_line,
            &format!("name = \"x\"\nz = {}{}", "[".repeat(500), "]".repeat(500)),
        )
        .as_bytes(),
        &["FILE:"],
    );
    g.file(
        "deep-inline-table",
        with_line(
            name_line,
            &format!(
                "name = \"x\"\nz = {}1{}",
                "{a=".repeat(300),
                "}".repeat(300)
            ),
        )
        .as_bytes(),
        &["FILE:"],
    );
    g.file(
        "unknown-top",
        format!("{paper}\nno_such_top = 1\n").as_bytes(),
        &["no_such_top"],
    );
    g.file(
        "bad-table-name",
        format!("{paper}\n[no_such_table]\nx = 1\n").as_bytes(),
        &["no_such_table"],
    );
    let mut big = paper.clone();
    while big.len() <= 1 << 20 {
        big.push_str(&format!("# {}\n", "p".repeat(1000)));
    }
    g.file(
        "over-1MiB",
        big.as_bytes(),
        &["exceeds the limit of 1048576 bytes"],
    );
    // A BOM is not TOML's: rejected naming the file and line 1 (the parser's rule).
    let mut bom = b"\xef\xbb\xbf".to_vec();
    bom.extend_from_slice(paper.as_bytes());
    g.valid_file("bom-or-error", &bom);
    // Valid: CRLF line ends; the built-in's own text; a 1 MiB file of comments and the scenario.
    g.valid_file("crlf", paper.replace('\n', "\r\n").as_bytes());
    g.valid_file("plain", paper.as_bytes());
    let mut near = paper.clone();
    while near.len() + 1002 <= 1 << 20 {
        near.push_str(&format!("# {}\n", "p".repeat(999)));
    }
    g.valid_file("just-under-1MiB", near.as_bytes());
}

/// Odd files and bad arguments of each subcommand.
#[cfg(unix)]
fn odd_files_and_arguments(g: &mut Gen) {
    use std::os::unix::fs::symlink;
    let d = g.dir.clone();
    let p = |n: &str| d.join(n);
    let ps = |n: &str| s(d.join(n).to_str().unwrap());
    std::fs::create_dir_all(p("a-dir")).unwrap();
    std::fs::write(p("victim"), "keep").unwrap();
    symlink(p("victim"), p("link-to-file")).unwrap();
    symlink(p("a-dir"), p("link-to-dir")).unwrap();
    symlink(p("nowhere"), p("dangling")).unwrap();
    symlink(p("loop-b"), p("loop-a")).unwrap();
    symlink(p("loop-a"), p("loop-b")).unwrap();
    let mkfifo = |n: &str| {
        Command::new("mkfifo")
            .arg(p(n))
            .status()
            .is_ok_and(|st| st.success())
    };
    let dev = p("chardev");
    let have_dev = Command::new("mknod")
        .arg(&dev)
        .args(["c", "1", "7"])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|st| st.success());
    // Scenario arguments.
    let scen_file = |g: &mut Gen, name: &str, path: &str, needles: &[&str]| {
        let out = g.out();
        let args = ["run", path, "--no-plot", "--out", out.to_str().unwrap()];
        g.cli(
            &format!("scenario/{name}"),
            &args,
            2,
            needles,
            Some(&out.clone()),
        );
    };
    scen_file(g, "directory", &ps("a-dir"), &["a-dir"]);
    scen_file(g, "link-to-dir", &ps("link-to-dir"), &["link-to-dir"]);
    scen_file(g, "dangling", &ps("dangling"), &["dangling"]);
    scen_file(g, "loop", &ps("loop-a"), &["loop-a"]);
    scen_file(g, "missing", &ps("missing.toml"), &["missing.toml"]);
    scen_file(g, "dev-null", "/dev/null", &["/dev/null"]);
    scen_file(
        g,
        "dev-zero",
        "/dev/zero",
        &["/dev/zero: input of more than 1048576 bytes"],
    );
    scen_file(g, "dev-urandom", "/dev/urandom", &["/dev/urandom"]);
    scen_file(g, "proc-self", "/proc/self/mem", &["/proc/self/mem"]);
    scen_file(g, "empty-name", "", &["scenario ``"]);
    scen_file(g, "newline-in-name", "no\nsuch", &["no\\nsuch"]);
    scen_file(g, "long-path", &"x/".repeat(3000), &["xxx|x/x/"]);
    scen_file(g, "long-component", &"y".repeat(300), &["yyy"]);
    scen_file(g, "not-builtin", "paper2", &["paper2"]);
    std::fs::write(p("empty.toml"), "").unwrap();
    if mkfifo("garbage.fifo") {
        let out = g.out();
        g.cases.push(Case {
            name: s("scenario/fifo-garbage"),
            args: vec![
                s("run"),
                ps("garbage.fifo"),
                s("--out"),
                s(out.to_str().unwrap()),
            ],
            code: 2,
            needles: vec![format!("{}:1", ps("garbage.fifo"))],
            out: Some(out),
            feed: Some((p("garbage.fifo"), b"= = =\n".to_vec())),
            ..Default::default()
        });
    }
    if mkfifo("big.fifo") {
        let out = g.out();
        g.cases.push(Case {
            name: s("scenario/fifo-5MB"),
            args: vec![
                s("run"),
                ps("big.fifo"),
                s("--out"),
                s(out.to_str().unwrap()),
            ],
            code: 2,
            needles: vec![s("exceeds the limit of 1048576 bytes")],
            out: Some(out),
            feed: Some((p("big.fifo"), vec![b'#'; 5_000_000])),
            ..Default::default()
        });
    }
    let out = g.out();
    g.cases.push(Case {
        name: s("scenario/stdin-5MB"),
        args: vec![
            s("run"),
            s("/dev/stdin"),
            s("--out"),
            s(out.to_str().unwrap()),
        ],
        code: 2,
        needles: vec![s("/dev/stdin: input of more than")],
        out: Some(out),
        stdin: Some(vec![b'#'; 5_000_000]),
        ..Default::default()
    });
    let out = g.out();
    g.cases.push(Case {
        name: s("scenario/stdin-binary"),
        args: vec![
            s("run"),
            s("/dev/stdin"),
            s("--out"),
            s(out.to_str().unwrap()),
        ],
        code: 2,
        needles: vec![s("/dev/stdin:1: not UTF-8")],
        out: Some(out),
        stdin: Some(b"\xff\xfe\x00\x01".to_vec()),
        ..Default::default()
    });

    // `--out` targets of every command that writes.
    // (tag, path, what a directory command says, what a file command says)
    let mut targets: Vec<(&str, String, &str, &str)> = vec![
        (
            "regular-file",
            ps("victim"),
            "is a regular file, not a directory",
            "",
        ),
        (
            "link-to-file",
            ps("link-to-file"),
            "is a regular file, not a directory",
            "is a symbolic link, not a regular file",
        ),
        (
            "dangling",
            ps("dangling"),
            "is a dangling symbolic link, not a directory",
            "is a symbolic link, not a regular file",
        ),
    ];
    if have_dev {
        targets.push((
            "device",
            s(dev.to_str().unwrap()),
            "is a character device, not a directory",
            "is a character device, not a regular file",
        ));
    }
    if mkfifo("out.fifo") {
        targets.push((
            "fifo",
            ps("out.fifo"),
            "is a FIFO, not a directory",
            "is a FIFO, not a regular file",
        ));
    }
    for (tag, target, what, file_what) in &targets {
        let t = target.as_str();
        g.cli(
            &format!("run-out/{tag}"),
            &["run", "paper-passive", "--out", t],
            2,
            &[what],
            None,
        );
        g.cli(
            &format!("sweep-out/{tag}"),
            &[
                "sweep",
                "paper-passive",
                "--param",
                "gravity=9:10:1",
                "--seeds",
                "1",
                "--out",
                t,
            ],
            2,
            &[what],
            None,
        );
        g.cli(
            &format!("compare-out/{tag}"),
            &["compare", "paper", "--out", t],
            2,
            &[what],
            None,
        );
        if *tag != "regular-file" {
            g.cli(
                &format!("urdf-out/{tag}"),
                &["export-urdf", "paper", "--out", t],
                2,
                &[file_what],
                None,
            );
        }
    }
    // A directory as a file target, and files inside an output directory.
    g.cli(
        "urdf-out/directory",
        &["export-urdf", "paper", "--out", &ps("a-dir")],
        2,
        &["a directory"],
        None,
    );
    g.cli(
        "urdf-out/missing-dir",
        &["export-urdf", "paper", "--out", &ps("no/such/dir/a.urdf")],
        1,
        &["writing", "no/such/dir"],
        None,
    );
    g.cli(
        "urdf-out/empty",
        &["export-urdf", "paper", "--out", ""],
        2,
        &["--out"],
        None,
    );
    for (i, name) in [
        "trace.csv",
        "summary.json",
        "schedule.csv",
        "trace.png",
        "scene.png",
    ]
    .iter()
    .enumerate()
    {
        let dir = p(&format!("outdir-{i}"));
        std::fs::create_dir_all(&dir).unwrap();
        symlink(p("victim"), dir.join(name)).unwrap();
        g.cli(
            &format!("run-out/inner-link-{name}"),
            &["run", "paper-passive", "--out", dir.to_str().unwrap()],
            2,
            &[name],
            None,
        );
    }
    for (i, name) in ["sweep.csv", "sweep.json", "sweep.png"].iter().enumerate() {
        let dir = p(&format!("sweepdir-{i}"));
        std::fs::create_dir_all(dir.join(name)).unwrap();
        g.cli(
            &format!("sweep-out/inner-dir-{name}"),
            &[
                "sweep",
                "paper-passive",
                "--param",
                "gravity=9:10:1",
                "--seeds",
                "1",
                "--out",
                dir.to_str().unwrap(),
            ],
            2,
            &[name],
            None,
        );
    }
    for (i, name) in ["comparison.md", "comparison.json", "timing.json", "runs"]
        .iter()
        .enumerate()
    {
        let dir = p(&format!("cmpdir-{i}"));
        std::fs::create_dir_all(&dir).unwrap();
        symlink(p("a-dir"), dir.join(name)).unwrap();
        g.cli(
            &format!("compare-out/inner-link-{name}"),
            &["compare", "paper", "--out", dir.to_str().unwrap()],
            2,
            &[name],
            None,
        );
    }

    // run.
    let o = g.out();
    let os = s(o.to_str().unwrap());
    for (tag, args, needles) in [
        (
            "unknown-flag",
            vec!["run", "paper", "--no-such"],
            vec!["--no-such"],
        ),
        ("no-scenario", vec!["run"], vec!["SCENARIO|required"]),
        (
            "two-scenarios",
            vec!["run", "paper", "paper-3d"],
            vec!["paper-3d"],
        ),
        (
            "set-missing-value",
            vec!["run", "paper", "--set"],
            vec!["--set"],
        ),
        (
            "out-missing-value",
            vec!["run", "paper", "--out"],
            vec!["--out"],
        ),
    ] {
        let mut a = args.clone();
        if tag != "out-missing-value" {
            a.extend(["--out", &os]);
        }
        g.cli(&format!("run/{tag}"), &a, 2, &needles, Some(&o));
    }
    // sweep --param.
    let sweep = |g: &mut Gen, tag: &str, extra: &[&str], needles: &[&str]| {
        let out = g.out();
        // `paper` (a trigger with `xi`), 0.1 s: a wrongly accepted case stays short.
        let mut a = vec![
            "sweep",
            "paper",
            "--set",
            "duration=0.1",
            "--out",
            out.to_str().unwrap(),
        ];
        if !extra.contains(&"--seeds") {
            a.extend(["--seeds", "1"]);
        }
        a.extend(extra);
        g.cli(&format!("sweep/{tag}"), &a, 2, needles, Some(&out.clone()));
    };
    for (i, param) in [
        "trigger.xi",
        "trigger.xi=",
        "=0:1:0.1",
        "trigger.xi=0:1",
        "trigger.xi=0:1:2:3",
        "trigger.xi=a:b:c",
        "trigger.xi=0.1:0.2:0",
        "trigger.xi=0.2:0.1:0.1",
        "trigger.xi=0.1:0.2:-0.1",
        "trigger.xi=nan:0.2:0.1",
        "trigger.xi=0.1:inf:0.1",
        "trigger.xi=0.1:0.2:nan",
        "trigger.xi=0.1:0.2:1e-300",
        "trigger.xi=0:1e308:1",
        "trigger.xi=-1e308:1e308:1e307",
        "trigger.xi=0.1:0.2:0.1:",
        "no_such=0.1:0.2:0.1",
        "trigger.no_such=0.1:0.2:0.1",
        "trigger.xi=0.5:1.5:0.5",
        "gravity=-1:0:1",
        "name=0:1:1",
        "arms.9.name=0:1:1",
        "trigger.xi=0.1:0.2:0.1e",
        "trigger.xi= 0.1 : 0.2 : 0.1 x",
    ]
    .iter()
    .enumerate()
    {
        sweep(
            g,
            &format!("param-{i}"),
            &["--param", param],
            &["--param|trigger|limit|no_such|gravity|name|arms"],
        );
    }
    for (tag, extra, needle) in [
        (
            "seeds-0",
            vec!["--param", "trigger.xi=0.1:0.2:0.1", "--seeds", "0"],
            "--seeds",
        ),
        (
            "seeds-neg",
            vec!["--param", "trigger.xi=0.1:0.2:0.1", "--seeds", "-1"],
            "--seeds",
        ),
        (
            "seeds-huge",
            vec!["--param", "trigger.xi=0.1:0.2:0.1", "--seeds", "100001"],
            "--seeds",
        ),
        (
            "seeds-text",
            vec!["--param", "trigger.xi=0.1:0.2:0.1", "--seeds", "ten"],
            "--seeds",
        ),
        (
            "jobs-0",
            vec!["--param", "trigger.xi=0.1:0.2:0.1", "--jobs", "0"],
            "--jobs",
        ),
        (
            "jobs-huge",
            vec!["--param", "trigger.xi=0.1:0.2:0.1", "--jobs", "257"],
            "--jobs",
        ),
        ("no-param", vec![], "--param"),
        (
            "set-bad",
            vec!["--param", "trigger.xi=0.1:0.2:0.1", "--set", "gravity=nan"],
            "gravity",
        ),
        (
            "runs-over",
            vec![
                "--param",
                "trigger.xi=0.0001:0.9999:0.0001",
                "--seeds",
                "1000",
            ],
            "limit",
        ),
    ] {
        sweep(g, tag, &extra, &[needle]);
    }
    // dynamics.
    let dynamics = |g: &mut Gen, tag: &str, a: &[&str], needles: &[&str]| {
        let mut args = vec!["dynamics"];
        args.extend(a);
        g.cli(&format!("dynamics/{tag}"), &args, 2, needles, None);
    };
    for (i, (base, q, qd, needle)) in [
        ("paper", "1e308,1e308,1e308", "", "--q"),
        ("paper", "0,0,0", "1e200,0,0", "--qd"),
        ("paper", "1001,0,0", "", "--q"),
        ("paper", "0,0,-1e4", "", "--q"),
        ("paper", "0,0,0", "0,0,1e5", "--qd"),
        ("paper", "0,0,0", "0,-10001,0", "--qd"),
        ("paper", "nan,0,0", "", "finite"),
        ("paper", "0,inf,0", "", "finite"),
        ("paper", "0,0,0", "0,0,-inf", "finite"),
        ("paper", "0,0", "", "--q"),
        ("paper", "0,0,0,0", "", "--q"),
        ("paper", "0,0,0", "0", "--qd"),
        ("paper", "a,b,c", "", "--q"),
        ("paper", "0,,0", "", "--q"),
        ("paper", "", "", "--q"),
        ("paper-3d", "1e308,0,0,0,0", "", "--q"),
        ("paper-3d", "0,0,0,0,0", "0,0,0,0,1e200", "--qd"),
        ("paper-3d", "0,0,0", "", "--q"),
        ("paper-3d-passive", "0,0,0,0,-5e3", "", "--q"),
        ("paper-passive", "0x1,0,0", "", "--q"),
    ]
    .iter()
    .enumerate()
    {
        let mut a = vec![*base, "--q", q];
        if !qd.is_empty() {
            a.extend(["--qd", qd]);
        }
        a.push("--json");
        dynamics(g, &format!("state-{i}"), &a, &[needle]);
    }
    for (tag, a, needle) in [
        (
            "arm-0",
            vec!["paper", "--arm", "0", "--q", "0,0,0"],
            "--arm",
        ),
        (
            "arm-3",
            vec!["paper", "--arm", "3", "--q", "0,0,0"],
            "--arm",
        ),
        (
            "arm-neg",
            vec!["paper", "--arm", "-1", "--q", "0,0,0"],
            "--arm",
        ),
        (
            "arm-huge",
            vec!["paper", "--arm", "99999999999999999999999", "--q", "0,0,0"],
            "--arm",
        ),
        ("no-q", vec!["paper"], "--q"),
        ("scenario", vec!["no-such", "--q", "0,0,0"], "no-such"),
        (
            "set",
            vec!["paper", "--q", "0,0,0", "--set", "arms.0.links.0.mass=-1"],
            "arms[0].links[0].mass",
        ),
    ] {
        dynamics(g, tag, &a, &[needle]);
    }
    // export-urdf.
    for (tag, a, needle) in [
        ("arm-0", vec!["export-urdf", "paper", "--arm", "0"], "--arm"),
        (
            "arm-9",
            vec!["export-urdf", "paper-3d", "--arm", "9"],
            "--arm",
        ),
        ("scenario", vec!["export-urdf", "no-such"], "no-such"),
        (
            "set",
            vec!["export-urdf", "paper", "--set", "object.mass=nan"],
            "object.mass",
        ),
    ] {
        g.cli(&format!("urdf/{tag}"), &a, 2, &[needle], None);
    }
    // compare.
    let out = g.out();
    for (tag, a, needle) in [
        ("base", vec!["compare", "no-such"], "no-such"),
        (
            "set",
            vec!["compare", "paper", "--set", "trigger.xi=2"],
            "trigger.xi",
        ),
        (
            "set-syntax",
            vec!["compare", "paper", "--set", "x"],
            "--set",
        ),
        (
            "base-dir",
            vec!["compare", d.to_str().unwrap()],
            d.to_str().unwrap(),
        ),
    ] {
        let mut a = a.clone();
        a.extend(["--out", out.to_str().unwrap()]);
        g.cli(
            &format!("compare/{tag}"),
            &a,
            2,
            &[needle],
            Some(&out.clone()),
        );
    }
    // keygen.
    std::fs::write(p("empty-key"), "").unwrap();
    let mut keygen_cases = vec![
        ("exists", ps("victim"), 2, "already exists"),
        ("exists-empty", ps("empty-key"), 2, "already exists"),
        ("directory", ps("a-dir"), 2, "already exists"),
        ("link", ps("link-to-file"), 2, "already exists"),
        ("dangling", ps("dangling"), 2, "already exists"),
        ("missing-dir", ps("no/such/k"), 1, "writing"),
        ("empty-path", s(""), 2, "<FILE>"),
    ];
    if have_dev {
        keygen_cases.push(("device", s(dev.to_str().unwrap()), 2, "already exists"));
    }
    for (tag, path, code, needle) in keygen_cases {
        g.cli(
            &format!("keygen/{tag}"),
            &["keygen", &path],
            code,
            &[needle],
            None,
        );
    }
    // serve-plant / control: keys, addresses, times, impairments (all found before any socket).
    let key = p("good.key");
    let o = Command::new(env!("CARGO_BIN_EXE_etcoop"))
        .args(["keygen", key.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success());
    std::fs::write(p("short.key"), "abcd\n").unwrap();
    std::fs::write(p("nonhex.key"), format!("{}\n", "g".repeat(64))).unwrap();
    std::fs::write(p("big.key"), "0".repeat(5000)).unwrap();
    std::fs::write(p("open.key"), "0".repeat(64)).unwrap();
    for k in ["short.key", "nonhex.key", "big.key"] {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(p(k), std::fs::Permissions::from_mode(0o600)).unwrap();
    }
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(p("open.key"), std::fs::Permissions::from_mode(0o644)).unwrap();
    }
    let ks = s(key.to_str().unwrap());
    let keys = [
        ("missing", ps("missing.key"), "missing.key"),
        ("dir", ps("a-dir"), "not a regular file"),
        ("dev-zero", s("/dev/zero"), "not a regular file"),
        ("short", ps("short.key"), "64 hexadecimal"),
        ("nonhex", ps("nonhex.key"), "hexadecimal digit"),
        ("big", ps("big.key"), "4096"),
        ("open", ps("open.key"), "group or others"),
        ("link-dir", ps("link-to-dir"), "not a regular file"),
    ];
    for (tag, k, needle) in &keys {
        let out = g.out();
        let args = [
            "serve-plant",
            "paper-passive",
            "--listen",
            "127.0.0.1:0",
            "--key-file",
            k,
            "--out",
            out.to_str().unwrap(),
        ];
        g.cli(
            &format!("serve-plant/key-{tag}"),
            &args,
            2,
            &[needle],
            Some(&out.clone()),
        );
        let args = [
            "control",
            "paper-passive",
            "--connect",
            "127.0.0.1:9",
            "--key-file",
            k,
        ];
        g.cli(&format!("control/key-{tag}"), &args, 2, &[needle], None);
    }
    for (tag, flag, value, needle) in [
        ("listen-garbage", "--listen", "not an address", "--listen"),
        ("listen-port", "--listen", "127.0.0.1:99999", "--listen"),
        ("listen-empty", "--listen", "", "--listen"),
        ("timeout-0", "--timeout", "0", "--timeout"),
        ("timeout-neg", "--timeout", "-1", "--timeout"),
        ("timeout-nan", "--timeout", "nan", "--timeout"),
        ("timeout-huge", "--timeout", "1e9", "--timeout"),
        ("wait-0", "--wait", "0", "--wait"),
        ("wait-inf", "--wait", "inf", "--wait"),
        ("impair-unknown", "--impair", "nosuch=1", "nosuch"),
        ("impair-loss", "--impair", "loss=2", "loss"),
        ("impair-loss-nan", "--impair", "loss=nan", "loss"),
        ("impair-delay", "--impair", "delay=-5ms", "delay"),
        ("impair-delay-unit", "--impair", "delay=5parsecs", "delay"),
        ("impair-garbage", "--impair", "===", "impair|="),
        ("impair-dup", "--impair", "dup=1.5", "dup"),
        ("impair-seed", "--impair", "seed=-1", "seed"),
    ] {
        let out = g.out();
        let mut args = vec![
            "serve-plant",
            "paper-passive",
            "--key-file",
            &ks,
            "--out",
            out.to_str().unwrap(),
        ];
        if flag != "--listen" {
            args.extend(["--listen", "127.0.0.1:0"]);
        }
        args.extend([flag, value]);
        g.cli(
            &format!("serve-plant/{tag}"),
            &args,
            2,
            &[needle],
            Some(&out.clone()),
        );
        if flag != "--listen" && flag != "--wait" {
            let args = [
                "control",
                "paper-passive",
                "--connect",
                "127.0.0.1:9",
                "--key-file",
                &ks,
                flag,
                value,
            ];
            g.cli(&format!("control/{tag}"), &args, 2, &[needle], None);
        }
    }
    g.cli(
        "control/connect-garbage",
        &[
            "control",
            "paper-passive",
            "--connect",
            "nowhere",
            "--key-file",
            &ks,
        ],
        2,
        &["--connect"],
        None,
    );
    g.cli(
        "serve-plant/scenario",
        &[
            "serve-plant",
            "no-such",
            "--listen",
            "127.0.0.1:0",
            "--key-file",
            &ks,
        ],
        2,
        &["no-such"],
        None,
    );
    // scenarios, unknown subcommand.
    g.cli(
        "scenarios/print",
        &["scenarios", "--print", "no-such"],
        2,
        &["no-such"],
        None,
    );
    g.cli(
        "scenarios/print-long",
        &["scenarios", "--print", &"z".repeat(5000)],
        2,
        &["zzz"],
        None,
    );
    g.cli(
        "top/unknown-command",
        &["no-such-command"],
        2,
        &["no-such-command"],
        None,
    );
}

#[derive(Debug)]
enum Outcome {
    Pass,
    Fail(String),
}

struct Ran {
    outcome: Outcome,
    code: Option<i32>,
    secs: f64,
}

fn run_case(c: &Case) -> Ran {
    let t0 = Instant::now();
    let done = |outcome: Outcome, code: Option<i32>| Ran {
        outcome,
        code,
        secs: t0.elapsed().as_secs_f64(),
    };
    if let Some((base, sets)) = &c.load {
        let r = std::panic::catch_unwind(|| etcoop_scenario::load(base, sets).map(|_| ()));
        match r {
            Err(_) => return done(Outcome::Fail("load panicked".into()), Some(101)),
            Ok(Ok(())) if c.valid => return done(Outcome::Pass, Some(0)),
            Ok(Ok(())) => return done(Outcome::Fail("accepted (load succeeded)".into()), Some(0)),
            Ok(Err(e)) if c.valid => {
                // A BOM may be refused, as long as the error names the file and line 1.
                let msg = e.to_string();
                if c.name.contains("bom") && msg.contains(":1:") && !msg.ends_with(": ") {
                    return done(Outcome::Pass, Some(2));
                }
                return done(Outcome::Fail(format!("valid case refused: {msg}")), Some(2));
            }
            Ok(Err(_)) => {}
        }
    }
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_etcoop"));
    cmd.args(&c.args)
        .stdin(if c.stdin.is_some() {
            Stdio::piped()
        } else {
            Stdio::null()
        })
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let feeder = c.feed.clone().map(|(fifo, bytes)| {
        std::thread::spawn(move || {
            // Opening blocks until the reader opens; an early close is fine.
            if let Ok(mut f) = std::fs::OpenOptions::new().write(true).open(&fifo) {
                let _ = std::io::Write::write_all(&mut f, &bytes);
            }
        })
    });
    let mut child = match cmd.spawn() {
        Ok(ch) => ch,
        Err(e) => return done(Outcome::Fail(format!("spawn: {e}")), None),
    };
    let writer = c.stdin.clone().and_then(|bytes| {
        child.stdin.take().map(|mut si| {
            std::thread::spawn(move || {
                let _ = std::io::Write::write_all(&mut si, &bytes);
            })
        })
    });
    let pid = child.id();
    let (tx, rx) = std::sync::mpsc::channel();
    let waiter = std::thread::spawn(move || {
        let _ = tx.send(child.wait_with_output());
    });
    let out = match rx.recv_timeout(HANG) {
        Ok(r) => r,
        Err(_) => {
            let _ = Command::new("kill").args(["-9", &pid.to_string()]).status();
            let _ = waiter.join();
            if let Some(f) = feeder {
                drop(f);
            }
            return done(
                Outcome::Fail(format!("hang: over {} s", HANG.as_secs())),
                None,
            );
        }
    };
    let _ = waiter.join();
    if let Some(w) = writer {
        let _ = w.join();
    }
    if let Some(f) = feeder {
        let _ = f.join();
    }
    let out = match out {
        Ok(o) => o,
        Err(e) => return done(Outcome::Fail(format!("wait: {e}")), None),
    };
    let code = out.status.code();
    let e = String::from_utf8_lossy(&out.stderr).into_owned();
    let mut why = Vec::new();
    if code != Some(c.code) {
        why.push(format!("exit {code:?}, expected {}", c.code));
    }
    if e.contains("panicked") || matches!(code, Some(101 | 134)) || code.is_none() {
        why.push("crash".into());
    }
    let first = e.lines().next().unwrap_or("");
    if e.lines().count() != 1 {
        why.push(format!("{} stderr lines", e.lines().count()));
    }
    if !first.starts_with("error: ") {
        why.push("no `error:` line".into());
    }
    if first.trim_end().ends_with(':') {
        why.push("empty message".into());
    }
    let named = c.needles.is_empty()
        || c.needles
            .iter()
            .any(|n| n.split('|').any(|alt| e.contains(alt)));
    if !named {
        why.push(format!("does not name {:?}", c.needles));
    }
    if let Some(o) = &c.out {
        if std::fs::symlink_metadata(o).is_ok() {
            why.push(format!("wrote {}", o.display()));
        }
    }
    let outcome = if why.is_empty() {
        Outcome::Pass
    } else {
        let shown: String = first.chars().take(300).collect();
        Outcome::Fail(format!("{}; stderr: {shown}", why.join(", ")))
    };
    done(outcome, code)
}

#[test]
fn the_bad_input_corpus_is_refused_cleanly() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("etcoop-bad-inputs");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut g = Gen {
        cases: Vec::new(),
        dir: dir.clone(),
        n: 0,
    };
    set_matrix(&mut g);
    documented_ranges(&mut g);
    files(&mut g);
    #[cfg(unix)]
    odd_files_and_arguments(&mut g);
    let cases = g.cases;
    let names: std::collections::HashSet<&str> = cases.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names.len(), cases.len(), "case names are unique");
    assert!(cases.len() >= 500, "{} cases", cases.len());

    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<(usize, Ran)>> = Mutex::new(Vec::new());
    let t0 = Instant::now();
    std::thread::scope(|sc| {
        for _ in 0..2 {
            sc.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                let Some(c) = cases.get(i) else { break };
                let r = run_case(c);
                results.lock().unwrap().push((i, r));
            });
        }
    });
    let mut results = results.into_inner().unwrap();
    results.sort_by_key(|r| r.0);
    let known = |n: &str| KNOWN_FAILING.iter().any(|k| n.starts_with(k));
    let mut by_code: BTreeMap<String, usize> = BTreeMap::new();
    let (mut crashes, mut hangs, mut in_process) = (0, 0, 0);
    let mut failures = Vec::new();
    let mut known_failing = Vec::new();
    let mut known_passing = Vec::new();
    let mut slowest = (0.0, "");
    for (i, r) in &results {
        let c = &cases[*i];
        *by_code
            .entry(r.code.map_or("signal".into(), |c| c.to_string()))
            .or_default() += 1;
        if c.args.is_empty() || matches!(&r.outcome, Outcome::Fail(m) if m.starts_with("accepted"))
        {
            in_process += 1;
        }
        if r.secs > slowest.0 {
            slowest = (r.secs, c.name.as_str());
        }
        match &r.outcome {
            Outcome::Fail(m) => {
                if m.contains("crash") || m.contains("panicked") {
                    crashes += 1;
                }
                if m.starts_with("hang") {
                    hangs += 1;
                }
                if known(&c.name) {
                    known_failing.push(format!("{}: {m}", c.name));
                } else {
                    failures.push(format!("{}: {m}", c.name));
                }
            }
            Outcome::Pass if known(&c.name) => known_passing.push(c.name.clone()),
            Outcome::Pass => {}
        }
    }
    eprintln!(
        "bad-input corpus: {} cases in {:.1} s ({} decided in-process); exits {:?}; {} crashes, {} hangs; slowest {:.2} s ({})",
        cases.len(),
        t0.elapsed().as_secs_f64(),
        in_process,
        by_code,
        crashes,
        hangs,
        slowest.0,
        slowest.1
    );
    if !known_failing.is_empty() {
        eprintln!("known failing ({}), not asserted:", known_failing.len());
        for k in &known_failing {
            eprintln!("  {k}");
        }
    }
    if !known_passing.is_empty() {
        eprintln!("listed as known failing but passing now: {known_passing:?}");
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}
