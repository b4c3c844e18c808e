//! Markdown tables and compact number formatting.
//!
//! [`markdown_table`] writes a GitHub-flavoured pipe table with the columns padded to a common
//! width (so the raw text reads as a table too); columns whose cells are all numbers are
//! right-aligned. [`fmt_num`] formats a number with a given count of significant digits, in
//! scientific notation when it is very small or very large.

/// A Markdown pipe table from `headers` and `rows` of already formatted cells.
///
/// Rows shorter than the widest row are padded with empty cells; `|` inside a cell is escaped
/// as `\|` and line breaks become spaces. A column is right-aligned (`---:`) when every
/// non-empty body cell in it parses as a number (`"1.5e-3"`, `"-2"`, `"NaN"`, `"inf"`).
/// Every line ends with `\n`.
///
/// ```
/// let t = etcoop_report::markdown_table(
///     &["controller".into(), "events".into()],
///     &[vec!["periodic".into(), "1000".into()], vec!["ET".into(), "87".into()]],
/// );
/// assert_eq!(
///     t,
///     "| controller | events |\n| ---------- | -----: |\n| periodic   |   1000 |\n| ET         |     87 |\n"
/// );
/// ```
pub fn markdown_table(headers: &[String], rows: &[Vec<String>]) -> String {
    let ncol = rows
        .iter()
        .map(Vec::len)
        .chain([headers.len()])
        .max()
        .unwrap_or(0);
    if ncol == 0 {
        return String::new();
    }
    let clean = |s: &str| s.replace('|', "\\|").replace(['\r', '\n'], " ");
    let cell = |row: &[String], j: usize| row.get(j).map_or(String::new(), |s| clean(s));
    let head: Vec<String> = (0..ncol).map(|j| cell(headers, j)).collect();
    let body: Vec<Vec<String>> = rows
        .iter()
        .map(|r| (0..ncol).map(|j| cell(r, j)).collect())
        .collect();
    let numeric: Vec<bool> = (0..ncol)
        .map(|j| {
            let mut cells = body.iter().map(|r| r[j].trim()).filter(|c| !c.is_empty());
            let mut any = false;
            let all = cells.all(|c| {
                any = true;
                c.parse::<f64>().is_ok()
            });
            any && all
        })
        .collect();
    let width: Vec<usize> = (0..ncol)
        .map(|j| {
            body.iter()
                .map(|r| r[j].chars().count())
                .chain([head[j].chars().count(), 3])
                .max()
                .unwrap_or(3)
        })
        .collect();
    let line = |cells: &[String]| {
        let mut s = String::from("|");
        for (j, c) in cells.iter().enumerate() {
            let pad = width[j] - c.chars().count();
            if numeric[j] {
                s.push_str(&format!(" {}{} |", " ".repeat(pad), c));
            } else {
                s.push_str(&format!(" {}{} |", c, " ".repeat(pad)));
            }
        }
        s.push('\n');
        s
    };
    let mut out = line(&head);
    out.push('|');
    for j in 0..ncol {
        if numeric[j] {
            out.push_str(&format!(" {}: |", "-".repeat(width[j] - 1)));
        } else {
            out.push_str(&format!(" {} |", "-".repeat(width[j])));
        }
    }
    out.push('\n');
    for r in &body {
        out.push_str(&line(r));
    }
    out
}

/// `x` with `sig` significant digits (clamped to 1..=17): fixed notation for
/// `1e-3 <= |x| < 1e5`, scientific (`1.23e-5`, `4.6e7`) outside; trailing zeros are kept, as
/// they carry the precision. `0` is `"0"`, non-finite values are `"NaN"`, `"inf"`, `"-inf"`.
///
/// ```
/// use etcoop_report::fmt_num;
/// assert_eq!(fmt_num(3.14159, 3), "3.14");
/// assert_eq!(fmt_num(0.000012345, 3), "1.23e-5");
/// assert_eq!(fmt_num(123456.0, 3), "1.23e5");
/// assert_eq!(fmt_num(1500.0, 2), "1500");
/// ```
pub fn fmt_num(x: f64, sig: usize) -> String {
    if x.is_nan() {
        return "NaN".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf".into() } else { "-inf".into() };
    }
    if x == 0.0 {
        return "0".into();
    }
    let sig = sig.clamp(1, 17);
    // Round to `sig` digits first: rounding can move the number into the next decade.
    let sci = format!("{:.*e}", sig - 1, x);
    let (mantissa, exp) = sci.split_once('e').expect("`{:e}` output has an exponent");
    let e: i32 = exp.parse().expect("`{:e}` exponent is an integer");
    if (-3..5).contains(&e) {
        let decimals = (sig as i32 - 1 - e).max(0) as usize;
        let rounded: f64 = sci.parse().expect("`{:e}` output parses");
        format!("{rounded:.decimals$}")
    } else {
        format!("{mantissa}e{e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(v: &[&str]) -> Vec<String> {
        v.iter().map(|x| x.to_string()).collect()
    }

    #[test]
    fn table_exact() {
        let t = markdown_table(
            &s(&["ctrl", "e_px [m]", "note"]),
            &[s(&["PD", "1.2e-3", "a|b"]), s(&["ET-PD", "0.0151"])],
        );
        assert_eq!(
            t,
            "| ctrl  | e_px [m] | note |\n\
             | ----- | -------: | ---- |\n\
             | PD    |   1.2e-3 | a\\|b |\n\
             | ET-PD |   0.0151 |      |\n"
        );
    }

    #[test]
    fn table_edge_cases() {
        assert_eq!(markdown_table(&[], &[]), "");
        assert_eq!(markdown_table(&s(&["a"]), &[]), "| a   |\n| --- |\n");
    }

    #[test]
    fn numbers() {
        assert_eq!(fmt_num(0.0, 3), "0");
        assert_eq!(fmt_num(-0.0, 3), "0");
        assert_eq!(fmt_num(1.0, 3), "1.00");
        assert_eq!(fmt_num(9.996, 3), "10.0");
        assert_eq!(fmt_num(-2.5e-4, 2), "-2.5e-4");
        assert_eq!(fmt_num(0.00123, 3), "0.00123");
        assert_eq!(fmt_num(99999.0, 3), "1.00e5");
        assert_eq!(fmt_num(12345.0, 3), "12300");
        assert_eq!(fmt_num(6.02e23, 3), "6.02e23");
        assert_eq!(fmt_num(f64::NAN, 3), "NaN");
        assert_eq!(fmt_num(f64::NEG_INFINITY, 3), "-inf");
        assert_eq!(fmt_num(0.5, 0), "0.5");
    }
}
