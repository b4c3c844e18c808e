//! `--set key=value` overrides on the TOML value tree, before deserialisation, so any field can
//! be overridden by its dotted path (`gravity=0`, `arms.0.links.1.mass=2`,
//! `controller.model_error=0.3`). The value is parsed as TOML (`0.3`, `"text"`, `[1, 2, 3]`,
//! `true`); a bare word that is not valid TOML is taken as a string (`controller.kind=none`).
//! Missing table keys are created (and then rejected by `deny_unknown_fields` if not a field).
//!
//! Changing the `kind` of a tagged section (`trigger.kind="tt"`, `controller.kind="ab"`,
//! `network.kind="bernoulli"`, `network.jitter.kind`, `kernels.<node>.exec.kind`, …) drops the
//! section's fields that the new kind does not have, so they take the new kind's defaults;
//! fields both kinds have keep their values. [`apply`] returns a one-line note naming the
//! dropped fields (the CLI prints it on stderr).
use toml::Value;

/// Most `.`-separated segments of a `--set` key (deeper keys would build value trees deep
/// enough to overflow the stack; no scenario field is deeper than a few levels).
pub const MAX_KEY_DEPTH: usize = 32;

/// Apply one `key=value` override. `Ok(Some(note))` when it changed a section's kind and
/// dropped fields of the old kind (the note names them).
pub fn apply(root: &mut Value, set: &str) -> Result<Option<String>, String> {
    let (key, raw) = set.split_once('=').ok_or("expected key=value")?;
    apply_value(root, key, parse_value(raw.trim()))
}

/// Set the field at the dotted path `key` to `value` (what [`apply`] does after parsing the
/// value; for callers that already hold a value, e.g. the Python bindings and sweeps). Returns
/// the note of a kind change, as [`apply`].
pub fn apply_value(root: &mut Value, key: &str, value: Value) -> Result<Option<String>, String> {
    let key = key.trim();
    if key.is_empty() {
        return Err("empty key".into());
    }
    let parts: Vec<&str> = key.split('.').collect();
    if parts.len() > MAX_KEY_DEPTH {
        return Err(format!(
            "key of {} segments exceeds the limit of {MAX_KEY_DEPTH}",
            parts.len()
        ));
    }
    let kind_change = match parts.split_last() {
        Some((&"kind", section)) => {
            crate::spec::kinds_in(root, section).and_then(|(path, kinds)| {
                let old = get(root, section)?.get("kind")?.as_str()?.to_string();
                let new = value.as_str()?.to_string();
                (old != new).then_some((section, path, kinds, old, new))
            })
        }
        _ => None,
    };
    set_at(root, &parts, value)?;
    Ok(kind_change.and_then(|(section, path, kinds, old, new)| {
        let t = get_mut(root, section)?.as_table_mut()?;
        let dropped = drop_foreign_fields(t, &path, kinds, &new);
        (!dropped.is_empty()).then(|| {
            let list: Vec<String> = dropped
                .iter()
                .map(|k| format!("`{}`", crate::decode::join(&path, k)))
                .collect();
            format!(
                "{path}.kind `{old}` -> `{new}`: dropped {} (not fields of `{new}`; they take its defaults)",
                list.join(", ")
            )
        })
    }))
}

/// The value at `parts` (table keys and array indices), if present.
fn get<'a>(root: &'a Value, parts: &[&str]) -> Option<&'a Value> {
    parts.iter().try_fold(root, |cur, p| match cur {
        Value::Table(t) => t.get(*p),
        Value::Array(a) => a.get(p.parse::<usize>().ok()?),
        _ => None,
    })
}

/// [`get`], mutable.
fn get_mut<'a>(root: &'a mut Value, parts: &[&str]) -> Option<&'a mut Value> {
    parts.iter().try_fold(root, |cur, p| match cur {
        Value::Table(t) => t.get_mut(*p),
        Value::Array(a) => a.get_mut(p.parse::<usize>().ok()?),
        _ => None,
    })
}

/// Remove from the tagged table `t` (at spec path `path`) the keys that kind `kind` reports as
/// unknown fields, one at a time, until its check passes or fails for another reason (which
/// the load then reports). Returns the removed keys, in order.
fn drop_foreign_fields(
    t: &mut toml::Table,
    path: &str,
    kinds: crate::decode::Kinds,
    kind: &str,
) -> Vec<String> {
    let mut dropped = Vec::new();
    let Some((_, check)) = kinds.iter().find(|k| k.0 == kind) else {
        return dropped;
    };
    for _ in 0..t.len() {
        let mut rest = t.clone();
        rest.remove("kind");
        let Err((p, m)) = check(Value::Table(rest), path) else {
            break;
        };
        let foreign = m
            .starts_with("unknown field `")
            .then(|| m["unknown field `".len()..].split('`').next())
            .flatten()
            .filter(|k| *k != "kind" && t.contains_key(*k) && p == crate::decode::join(path, k))
            .map(str::to_string);
        match foreign {
            Some(k) => {
                t.remove(&k);
                dropped.push(k);
            }
            None => break,
        }
    }
    dropped
}

/// Set the value at `parts`, creating missing tables.
fn set_at(root: &mut Value, parts: &[&str], value: Value) -> Result<(), String> {
    let mut cur = root;
    for (i, p) in parts.iter().enumerate() {
        let last = i + 1 == parts.len();
        let path = parts[..=i].join(".");
        cur = match cur {
            Value::Table(t) => {
                if last {
                    t.insert(p.to_string(), value);
                    return Ok(());
                }
                t.entry(p.to_string())
                    .or_insert_with(|| Value::Table(Default::default()))
            }
            Value::Array(a) => {
                let idx: usize = p
                    .parse()
                    .map_err(|_| format!("`{path}`: `{p}` is not an array index"))?;
                let len = a.len();
                let slot = a.get_mut(idx).ok_or(format!(
                    "`{path}`: index {idx} out of range (array has {len} entries)"
                ))?;
                if last {
                    *slot = value;
                    return Ok(());
                }
                slot
            }
            _ => {
                return Err(format!(
                    "`{}` is not a table or array",
                    parts[..i].join(".")
                ))
            }
        };
    }
    Ok(())
}

/// The value of a `--set`: TOML (`0.3`, `"text"`, `[1, 2]`, `{ kind = "tt" }`), or the raw text
/// as a string when it is not valid TOML.
pub fn parse_value(raw: &str) -> Value {
    match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
        Ok(mut t) => t.remove("v").unwrap_or(Value::String(raw.into())),
        Err(_) => Value::String(raw.to_string()),
    }
}
