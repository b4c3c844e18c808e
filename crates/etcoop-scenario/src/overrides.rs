//! `--set key=value` overrides on the TOML value tree, before deserialisation, so any field can
//! be overridden by its dotted path (`gravity=0`, `arms.0.links.1.mass=2`,
//! `controller.model_error=0.3`). The value is parsed as TOML (`0.3`, `"text"`, `[1, 2, 3]`,
//! `true`); a bare word that is not valid TOML is taken as a string (`controller.kind=none`).
//! Missing table keys are created (and then rejected by `deny_unknown_fields` if not a field).
use toml::Value;

/// Most `.`-separated segments of a `--set` key (deeper keys would build value trees deep
/// enough to overflow the stack; no scenario field is deeper than a few levels).
pub const MAX_KEY_DEPTH: usize = 32;

/// Apply one `key=value` override.
pub fn apply(root: &mut Value, set: &str) -> Result<(), String> {
    let (key, raw) = set.split_once('=').ok_or("expected key=value")?;
    apply_value(root, key, parse_value(raw.trim()))
}

/// Set the field at the dotted path `key` to `value` (what [`apply`] does after parsing the
/// value; for callers that already hold a value, e.g. the Python bindings and sweeps).
pub fn apply_value(root: &mut Value, key: &str, value: Value) -> Result<(), String> {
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
