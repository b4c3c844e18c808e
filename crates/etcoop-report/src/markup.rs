//! A small math markup for every text a figure draws (titles, axis descriptions, legends,
//! ticks), rendered the same way on the PNG and the SVG backend.
//!
//! | markup | drawn as |
//! | --- | --- |
//! | `e_x`, `e_{p_x}` | subscript (one character, or a braced group; groups nest: `e_{p_x}` lowers `x` twice) |
//! | `t^2`, `10^{-3}` | superscript |
//! | `\hat{λ}` or `λ̂` (U+0302 after the letter) | the letter with a hat drawn above it |
//! | `\_`, `\^`, `\\` | a literal `_`, `^`, `\` |
//!
//! Greek letters and symbols are plain Unicode (the embedded DejaVu Sans has them): `φ`, `λ`,
//! `τ`, `Σ`, `·`. A text without any of `_ ^ \` or U+0302 is passed to the backend unchanged,
//! so unmarked labels render as plain text.
//!
//! The text is split into [`Run`]s (a piece of text at one level, with the hats it carries);
//! the backend ([`crate::canvas`]) measures each run with the embedded font, places the runs on a
//! common baseline — lowered and at 70 % size for a subscript, raised for a superscript — and
//! draws each as ordinary text, the hats as two short strokes.

/// The combining circumflex accent.
const COMBINING_HAT: char = '\u{302}';

/// Relative size of one level of sub- or superscript.
pub(crate) const SCRIPT_SCALE: f64 = 0.7;

/// One piece of text at one script level.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Run {
    /// The characters to draw (hats removed).
    pub text: String,
    /// 0 = base line, > 0 = subscript depth, < 0 = superscript height.
    pub level: i32,
    /// Character indices (into `text`'s chars) that carry a hat.
    pub hats: Vec<usize>,
}

/// Whether `text` needs the markup renderer at all.
pub(crate) fn has_markup(text: &str) -> bool {
    text.chars()
        .any(|c| matches!(c, '_' | '^' | '\\') || c == COMBINING_HAT)
}

/// Splits `text` into runs. Never fails: an unbalanced brace or a trailing `_` is drawn as is.
pub(crate) fn parse(text: &str) -> Vec<Run> {
    let chars: Vec<char> = text.chars().collect();
    let mut runs: Vec<Run> = Vec::new();
    let mut i = 0;
    // Stack of levels of the open braced groups; `pending` = level for the next single char.
    let mut stack: Vec<i32> = vec![0];
    let mut pending: Option<i32> = None;
    let mut hat_next = false;
    let mut hat_group: Option<usize> = None; // depth of the `\hat{` group
    while i < chars.len() {
        let c = chars[i];
        let base = *stack.last().unwrap_or(&0);
        match c {
            '\\' if i + 1 < chars.len() && matches!(chars[i + 1], '_' | '^' | '\\' | '{' | '}') => {
                push_char(
                    &mut runs,
                    pending.take().unwrap_or(base),
                    chars[i + 1],
                    hat_next,
                );
                hat_next = false;
                i += 2;
                continue;
            }
            '\\' if chars[i..].starts_with(&['\\', 'h', 'a', 't', '{']) => {
                stack.push(pending.take().unwrap_or(base));
                hat_group = Some(stack.len());
                i += 5;
                continue;
            }
            '_' | '^' if i + 1 < chars.len() => {
                let step = if c == '_' { 1 } else { -1 };
                let level = pending.take().unwrap_or(base) + step;
                if chars[i + 1] == '{' {
                    stack.push(level);
                    i += 2;
                } else {
                    pending = Some(level);
                    i += 1;
                }
                continue;
            }
            '{' => {
                stack.push(pending.take().unwrap_or(base));
                i += 1;
                continue;
            }
            '}' if stack.len() > 1 => {
                if hat_group == Some(stack.len()) {
                    hat_group = None;
                }
                stack.pop();
                i += 1;
                continue;
            }
            COMBINING_HAT => {
                if let Some(run) = runs.last_mut() {
                    let n = run.text.chars().count();
                    if n > 0 && !run.hats.contains(&(n - 1)) {
                        run.hats.push(n - 1);
                    }
                }
                i += 1;
                continue;
            }
            _ => {}
        }
        let level = pending.take().unwrap_or(base);
        push_char(&mut runs, level, c, hat_next || hat_group.is_some());
        hat_next = false;
        i += 1;
    }
    runs
}

fn push_char(runs: &mut Vec<Run>, level: i32, c: char, hat: bool) {
    match runs.last_mut() {
        Some(run) if run.level == level => {
            if hat {
                run.hats.push(run.text.chars().count());
            }
            run.text.push(c);
        }
        _ => runs.push(Run {
            text: c.to_string(),
            level,
            hats: if hat { vec![0] } else { Vec::new() },
        }),
    }
}

/// The plain text a reader would type for `text` (markup removed), e.g. for an HTML `alt`.
pub fn plain(text: &str) -> String {
    let mut out = String::new();
    for run in parse(text) {
        for (k, c) in run.text.chars().enumerate() {
            out.push(c);
            if run.hats.contains(&k) {
                out.push(COMBINING_HAT);
            }
        }
    }
    out
}

/// Relative size of a second (and deeper) level, against the base size.
const SCRIPT_SCRIPT_SCALE: f64 = 0.58;

/// Font size of a run at `level` for a base size: 70 % for a first-level script, 58 % deeper
/// (TeX's script and scriptscript sizes, a little larger so that pixels stay legible).
pub(crate) fn run_size(base: f64, level: i32) -> f64 {
    match level.unsigned_abs() {
        0 => base,
        1 => base * SCRIPT_SCALE,
        _ => base * SCRIPT_SCRIPT_SCALE,
    }
}

/// Baseline shift (down positive, px) of a run at `level` for a base size.
pub(crate) fn run_shift(base: f64, level: i32) -> f64 {
    let depth = f64::from(level.unsigned_abs().min(2));
    if level > 0 {
        0.20 * base * depth.min(1.0) + 0.10 * base * (depth - 1.0).max(0.0)
    } else {
        -(0.36 * base * depth.min(1.0) + 0.16 * base * (depth - 1.0).max(0.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn levels(text: &str) -> Vec<(String, i32)> {
        parse(text).into_iter().map(|r| (r.text, r.level)).collect()
    }

    #[test]
    fn subscripts_superscripts_and_groups() {
        assert_eq!(
            levels("e_px"),
            vec![("e".into(), 0), ("p".into(), 1), ("x".into(), 0)]
        );
        assert_eq!(
            levels("e_{p_x} [mm]"),
            vec![
                ("e".into(), 0),
                ("p".into(), 1),
                ("x".into(), 2),
                (" [mm]".into(), 0)
            ]
        );
        assert_eq!(levels("F_{I,x}"), vec![("F".into(), 0), ("I,x".into(), 1)]);
        assert_eq!(levels("10^{-3}"), vec![("10".into(), 0), ("-3".into(), -1)]);
        assert_eq!(levels("a\\_b"), vec![("a_b".into(), 0)]);
        // Unbalanced or trailing markup is drawn as is, never lost.
        assert_eq!(levels("x_"), vec![("x_".into(), 0)]);
        assert_eq!(levels("a}b"), vec![("a}b".into(), 0)]);
    }

    #[test]
    fn hats_by_command_and_by_combining_mark() {
        let r = parse("\\hat{λ}_1");
        assert_eq!(r[0].text, "λ");
        assert_eq!(r[0].hats, vec![0]);
        assert_eq!((r[1].text.as_str(), r[1].level), ("1", 1));
        let r = parse("Λ\u{302} vs Λ");
        assert_eq!(r[0].text, "Λ vs Λ");
        assert_eq!(r[0].hats, vec![0]);
        assert_eq!(plain("\\hat{λ}_{1}"), "λ\u{302}1");
    }

    #[test]
    fn plain_text_passes_through() {
        assert!(!has_markup("t [s]"));
        assert!(has_markup("e_px"));
        assert_eq!(levels("t [s]"), vec![("t [s]".into(), 0)]);
    }
}
