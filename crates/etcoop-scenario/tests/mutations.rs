//! Every field of every built-in scenario, mutated: a wrong type, NaN, +inf, −inf, a negative,
//! a huge value, and an unknown key in every table. Each mutation either fails with a one-line
//! error that names the field's full path, or is admissible and then runs (3 samples) without
//! panic and without a non-finite value in the trace.
//!
//! Fields are enumerated from the built-in TOML trees themselves, so fields added later (new
//! controller gains, new scenarios) are covered without touching this file.
//!
//! Admissibility is decided by the validator (`compile`), not by this test: the test only
//! checks that a rejection names the field and that an accepted value runs. A rejection names
//! the field when the message contains its path (`controller.c2[1]`), or, for the coupled
//! geometric checks (reachability and singularity of the start and of the reference), the
//! array field it belongs to (`arms[1].base` for `arms[1].base[0]`, `arms[1].links` for
//! `arms[1].links[0].length`, `object.initial_pose` for `object.initial_pose[2]`).
use etcoop_scenario::{builtins, load_value};
use toml::Value;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    WrongType,
    Nan,
    PosInf,
    NegInf,
    Negative,
    Huge,
    UnknownKey,
}

#[derive(Clone, Debug)]
enum Seg {
    Key(String),
    Index(usize),
}

/// Spec-notation path of a segment list (`arms[0].links[1].mass`).
fn path_of(segs: &[Seg]) -> String {
    let mut p = String::new();
    for s in segs {
        match s {
            Seg::Key(k) => {
                if !p.is_empty() {
                    p.push('.');
                }
                p.push_str(k);
            }
            Seg::Index(i) => p.push_str(&format!("[{i}]")),
        }
    }
    p
}

fn get_mut<'a>(v: &'a mut Value, segs: &[Seg]) -> &'a mut Value {
    segs.iter().fold(v, |v, s| match s {
        Seg::Key(k) => v.get_mut(k.as_str()).unwrap(),
        Seg::Index(i) => v.get_mut(*i).unwrap(),
    })
}

/// Every node of the tree below the root: (segments, is table).
fn nodes(v: &Value, segs: &mut Vec<Seg>, out: &mut Vec<(Vec<Seg>, bool)>) {
    match v {
        Value::Table(t) => {
            for (k, x) in t {
                segs.push(Seg::Key(k.clone()));
                out.push((segs.clone(), x.is_table()));
                nodes(x, segs, out);
                segs.pop();
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                segs.push(Seg::Index(i));
                out.push((segs.clone(), x.is_table()));
                nodes(x, segs, out);
                segs.pop();
            }
        }
        _ => {}
    }
}

/// The mutated value for a kind, or `None` when the kind does not apply to this node.
fn mutated(old: &Value, kind: Kind) -> Option<Value> {
    let num = old.as_float().or(old.as_integer().map(|i| i as f64));
    Some(match kind {
        Kind::WrongType => match old {
            Value::String(_) => Value::Integer(7),
            _ => Value::String("x".into()),
        },
        Kind::Nan => Value::Float(f64::NAN),
        Kind::PosInf => Value::Float(f64::INFINITY),
        Kind::NegInf => Value::Float(f64::NEG_INFINITY),
        Kind::Negative => match (old, num) {
            (Value::Integer(i), _) => Value::Integer(if *i == 0 { -1 } else { -i.abs() }),
            (_, Some(x)) => Value::Float(if x == 0.0 { -1.0 } else { -x.abs() }),
            _ => Value::Float(-1.0),
        },
        Kind::Huge => match old {
            Value::Integer(_) => Value::Integer(i64::MAX),
            _ => Value::Float(1e300),
        },
        Kind::UnknownKey => return None,
    })
}

/// Names that count as naming `path` (see the module doc).
fn accepted_names(path: &str) -> Vec<String> {
    let mut names = vec![path.to_string()];
    if path.ends_with(']') {
        if let Some(i) = path.rfind('[') {
            names.push(path[..i].to_string());
        }
    }
    if let Some(i) = path.find(".links[") {
        names.push(path[..i + ".links".len()].to_string());
    }
    names
}

struct Tally {
    total: usize,
    rejected: usize,
    admissible: usize,
    per_kind: Vec<(Kind, usize, usize)>,
    fields: std::collections::BTreeSet<String>,
}

fn check(name: &str, tree: &Value, segs: &[Seg], kind: Kind, new: Value, t: &mut Tally) {
    let mut v = tree.clone();
    let mut path = path_of(segs);
    if kind == Kind::UnknownKey {
        let table = if segs.is_empty() {
            &mut v
        } else {
            get_mut(&mut v, segs)
        };
        table
            .as_table_mut()
            .unwrap()
            .insert("zz_unknown".into(), new.clone());
        path = if path.is_empty() {
            "zz_unknown".into()
        } else {
            format!("{path}.zz_unknown")
        };
    } else {
        *get_mut(&mut v, segs) = new.clone();
    }
    t.total += 1;
    t.fields.insert(format!("{name}:{path}"));
    let entry = t.per_kind.iter_mut().find(|e| e.0 == kind).unwrap();
    let origin = format!("built-in `{name}`");
    match load_value(&origin, v.clone()) {
        Err(e) => {
            let m = e.to_string();
            assert!(!m.contains('\n'), "{name} {path} {kind:?}: multi-line: {m}");
            assert!(
                accepted_names(&path).iter().any(|n| m.contains(n.as_str())),
                "{name}: {path} = {new} ({kind:?}): the error does not name the field: {m}"
            );
            t.rejected += 1;
            entry.1 += 1;
        }
        Ok(c) => {
            // Admissible: run 3 samples.
            let dt = c.run.sample_time;
            v.as_table_mut()
                .unwrap()
                .insert("duration".into(), Value::Float(3.0 * dt));
            let c = load_value(&origin, v).unwrap_or_else(|e| {
                panic!("{name}: {path} = {new} ({kind:?}) admissible, but not with 3 samples: {e}")
            });
            match c.run() {
                Ok((out, _)) => {
                    assert!(
                        out.trace.data.iter().all(|x| x.is_finite()),
                        "{name}: {path} = {new}: non-finite value in the trace"
                    );
                    if out.summary.diverged {
                        assert!(out.summary.divergence_reason.is_some());
                    }
                }
                Err(e) => {
                    panic!("{name}: {path} = {new} ({kind:?}) compiled but did not start: {e}")
                }
            }
            if std::env::var("MUT_LIST").is_ok() {
                eprintln!("admissible {name} {path} = {new}");
            }
            t.admissible += 1;
            entry.2 += 1;
        }
    }
}

#[test]
fn every_field_of_every_builtin_rejects_bad_values_by_name() {
    let kinds = [
        Kind::WrongType,
        Kind::Nan,
        Kind::PosInf,
        Kind::NegInf,
        Kind::Negative,
        Kind::Huge,
        Kind::UnknownKey,
    ];
    let mut t = Tally {
        total: 0,
        rejected: 0,
        admissible: 0,
        per_kind: kinds.iter().map(|k| (*k, 0, 0)).collect(),
        fields: Default::default(),
    };
    for (name, _, text) in builtins::BUILTINS {
        let tree: Value = toml::from_str(text).unwrap();
        assert!(load_value("x", tree.clone()).is_ok(), "{name} must load");
        let mut all = Vec::new();
        nodes(&tree, &mut Vec::new(), &mut all);
        // The root table gets an unknown key too.
        check(
            name,
            &tree,
            &[],
            Kind::UnknownKey,
            Value::Integer(1),
            &mut t,
        );
        for (segs, is_table) in &all {
            let old = {
                let mut v = tree.clone();
                get_mut(&mut v, segs).clone()
            };
            if *is_table {
                check(
                    name,
                    &tree,
                    segs,
                    Kind::UnknownKey,
                    Value::Integer(1),
                    &mut t,
                );
                check(
                    name,
                    &tree,
                    segs,
                    Kind::WrongType,
                    Value::Integer(3),
                    &mut t,
                );
                continue;
            }
            for &k in &kinds {
                if let Some(new) = mutated(&old, k) {
                    check(name, &tree, segs, k, new, &mut t);
                }
            }
        }
    }
    eprintln!(
        "mutations: {} ({} fields and tables of {} built-ins), rejected by name {}, admissible and ran {}",
        t.total,
        t.fields.len(),
        builtins::BUILTINS.len(),
        t.rejected,
        t.admissible
    );
    for (k, r, a) in &t.per_kind {
        eprintln!("  {k:?}: rejected {r}, admissible {a}");
    }
    assert_eq!(t.rejected + t.admissible, t.total);
    // Not vacuous: every built-in contributes, and both outcomes occur.
    assert!(t.total > 200 * builtins::BUILTINS.len(), "{}", t.total);
    assert!(t.admissible > 0 && t.rejected > t.admissible);
    // NaN, ±inf and huge values are never admissible for a real number.
    for (k, _, a) in &t.per_kind {
        if matches!(
            k,
            Kind::Nan | Kind::PosInf | Kind::NegInf | Kind::UnknownKey | Kind::WrongType
        ) {
            assert_eq!(*a, 0, "{k:?} was admitted somewhere");
        }
    }
}
