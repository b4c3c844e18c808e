//! What a run produces: a columnar table with one row per controller sample. Metrics are pure
//! functions of it and reports only read it (style.md §10). Column names are documented in
//! `docs/outputs.md`; arms and joints are numbered from 1 as in the paper.
use std::io::Write;

/// A table of named `f64` columns, stored row-major.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    /// Column names.
    pub names: Vec<String>,
    /// Row-major values (`rows × names.len()`).
    pub data: Vec<f64>,
}

impl Trace {
    /// Empty trace with these columns and room for `rows` rows.
    pub fn new(names: Vec<String>, rows: usize) -> Self {
        let n = names.len();
        Trace {
            names,
            data: Vec::with_capacity(rows * n),
        }
    }

    /// Number of columns.
    pub fn ncols(&self) -> usize {
        self.names.len()
    }

    /// Number of rows.
    pub fn nrows(&self) -> usize {
        if self.names.is_empty() {
            0
        } else {
            self.data.len() / self.names.len()
        }
    }

    /// Index of a column.
    pub fn col_index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// A column as a new vector (allocates; for metrics and reports).
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let c = self.col_index(name)?;
        let n = self.ncols();
        Some(self.data.iter().skip(c).step_by(n).copied().collect())
    }

    /// Row `r`.
    pub fn row(&self, r: usize) -> &[f64] {
        let n = self.ncols();
        &self.data[r * n..(r + 1) * n]
    }

    /// Append one row (must have `ncols` values).
    pub fn push_row(&mut self, row: &[f64]) {
        debug_assert_eq!(row.len(), self.ncols());
        self.data.extend_from_slice(row);
    }

    /// Write as CSV (header + rows; numbers in Rust's shortest round-trip form, so the file is
    /// byte-identical for identical runs). The digits come from [`push_f64`] (the bytes of
    /// `format!("{v}")`, cheaper).
    pub fn write_csv<W: Write>(&self, mut w: W) -> std::io::Result<()> {
        writeln!(w, "{}", self.names.join(","))?;
        let n = self.ncols();
        let mut line: Vec<u8> = Vec::with_capacity(n * 24);
        let mut buf = zmij::Buffer::new();
        for r in 0..self.nrows() {
            line.clear();
            for (c, v) in self.row(r).iter().enumerate() {
                if c > 0 {
                    line.push(b',');
                }
                push_f64(&mut line, *v, &mut buf);
            }
            line.push(b'\n');
            w.write_all(&line)?;
        }
        Ok(())
    }
}

/// Append `v` to `out` exactly as `format!("{v}")` writes it (Rust's `Display`: the shortest
/// digits that round-trip, the closest of those, positional notation, no trailing `.0`), using
/// zmij (Schubfach) for the digits. Both algorithms return the shortest round-tripping digits
/// closest to `v` and include the rounding interval's ends for even mantissas; they can differ
/// only on an exact tie between two shortest candidates (Rust rounds half up), which needs
/// 16–17 digits and a value `v = (D + ½)·10^k` exactly: that case is detected with exact
/// integer arithmetic and, like non-finite and subnormal values, or any case whose check
/// would overflow, written by `Display` itself. Positional outputs (most of a trace) are
/// copied as zmij writes them (`push_positional`); exponent forms are laid out here.
/// Checked against `Display` on 10⁶ values (`tests/trace_format.rs`; 2·10⁷ once, by hand) and
/// by every built-in's golden digest.
pub fn push_f64(out: &mut Vec<u8>, v: f64, buf: &mut zmij::Buffer) {
    if !push_f64_fast(out, v, buf) {
        let _ = write!(out, "{v}");
    }
}

/// `5^e` for `e ≤ 55` (`5^55 < 2^128`).
const POW5: [u128; 56] = {
    let mut t = [1u128; 56];
    let mut i = 1;
    while i < 56 {
        t[i] = t[i - 1] * 5;
        i += 1;
    }
    t
};

/// zmij's positional forms (no exponent: `12.345`, `0.00123`, `1200.0`) are already `Display`'s
/// bytes, but for the `.0` that `Display` leaves off integers. They are copied as they are
/// unless an exact tie is possible (16 or more significant digits and the power-of-two test
/// below passing), or the digits have a shape this does not expect: then `None`, and
/// [`push_f64_fast`]'s general path decides.
#[inline]
fn push_positional(out: &mut Vec<u8>, s: &[u8], bits: u64, bexp: i32) -> Option<bool> {
    let neg = s[0] == b'-';
    let mut body = if neg { &s[1..] } else { s };
    // One pass: no exponent, and where the point is.
    let mut dot = None;
    for (i, c) in body.iter().enumerate() {
        match *c {
            b'e' => return None,
            b'.' => dot = Some(i),
            _ => {}
        }
    }
    if body.len() >= 2 && dot == Some(body.len() - 2) && body[body.len() - 1] == b'0' {
        body = &body[..body.len() - 2];
        dot = None;
    }
    if dot.is_some() && body[body.len() - 1] == b'0' {
        return None;
    }
    // Significant digits and the decimal point (value = 0.d₁…d_len × 10^point), as below.
    let (len, point) = match dot {
        Some(1) if body[0] == b'0' => {
            let z = body[2..].iter().take_while(|c| **c == b'0').count();
            (body.len() - 2 - z, -(z as i32))
        }
        Some(d) => (body.len() - 1, d as i32),
        None => {
            let tz = body.iter().rev().take_while(|c| **c == b'0').count();
            (body.len() - tz, body.len() as i32)
        }
    };
    if len == 0 {
        return None;
    }
    if len >= 16 {
        let m = (bits & ((1u64 << 52) - 1)) | (1u64 << 52);
        let p2 = bexp - 1075 + 1 + m.trailing_zeros() as i32;
        if p2 == point - len as i32 {
            return None;
        }
    }
    out.extend_from_slice(&s[..body.len() + neg as usize]);
    Some(true)
}

fn push_f64_fast(out: &mut Vec<u8>, v: f64, buf: &mut zmij::Buffer) -> bool {
    let bits = v.to_bits();
    let bexp = ((bits >> 52) & 0x7ff) as i32;
    if v == 0.0 {
        out.extend_from_slice(if bits >> 63 == 1 { b"-0" } else { b"0" });
        return true;
    }
    if bexp == 0 || bexp == 0x7ff {
        return false;
    }
    let s = buf.format_finite(v).as_bytes();
    if let Some(done) = push_positional(out, s, bits, bexp) {
        return done;
    }
    let s = if s[0] == b'-' { &s[1..] } else { s };
    // Digits of the mantissa, the count before the point, and the decimal exponent.
    let mut digits = [0u8; 24];
    let mut nd = 0usize;
    let mut int_len: Option<usize> = None;
    let mut exp10 = 0i32;
    let mut i = 0;
    while i < s.len() {
        match s[i] {
            b'.' => int_len = Some(nd),
            b'e' => {
                let (neg, rest) = match s.get(i + 1) {
                    Some(b'-') => (true, &s[i + 2..]),
                    _ => (false, &s[i + 1..]),
                };
                if rest.is_empty() || rest.len() > 4 {
                    return false;
                }
                let mut e = 0i32;
                for c in rest {
                    if !c.is_ascii_digit() {
                        return false;
                    }
                    e = e * 10 + (c - b'0') as i32;
                }
                exp10 = if neg { -e } else { e };
                break;
            }
            d @ b'0'..=b'9' => {
                if nd == digits.len() {
                    return false;
                }
                digits[nd] = d;
                nd += 1;
            }
            _ => return false,
        }
        i += 1;
    }
    // Value = 0.d₁d₂…d_nd × 10^point.
    let mut point = int_len.unwrap_or(nd) as i32 + exp10;
    let lead = digits[..nd].iter().take_while(|d| **d == b'0').count();
    point -= lead as i32;
    let mut end = nd;
    while end > lead && digits[end - 1] == b'0' {
        end -= 1;
    }
    let ds = &digits[lead..end];
    let len = ds.len() as i32;
    if ds.is_empty() || len > 17 {
        return false;
    }
    // Exact-tie check: 2|v| = (2D + 1)·10^k, k = point − len (D the digit string). With
    // |v| = m_o·2^(p2 − 1), m_o odd, and 2D + 1 odd, the powers of two force p2 = k; then
    // k ≥ 0: m_o = (2D + 1)·5^k, k < 0: m_o·5^(−k) = 2D + 1.
    if len >= 16 {
        let k = point - len;
        let m = (bits & ((1u64 << 52) - 1)) | (1u64 << 52);
        let tz = m.trailing_zeros() as i32;
        let p2 = bexp - 1075 + 1 + tz;
        if p2 == k {
            let d: u128 = ds.iter().fold(0u128, |a, c| a * 10 + (c - b'0') as u128);
            let l = 2 * d + 1;
            let mo = (m >> tz) as u128;
            let e = k.unsigned_abs() as usize;
            if e >= POW5.len() {
                return false;
            }
            let tie = if k >= 0 {
                l.checked_mul(POW5[e]).is_none_or(|r| r == mo)
            } else {
                mo.checked_mul(POW5[e]).is_none_or(|r| r == l)
            };
            if tie {
                return false;
            }
        }
    }
    if v < 0.0 {
        out.push(b'-');
    }
    if point <= 0 {
        out.extend_from_slice(b"0.");
        out.resize(out.len() + (-point) as usize, b'0');
        out.extend_from_slice(ds);
    } else if point >= len {
        out.extend_from_slice(ds);
        out.resize(out.len() + (point - len) as usize, b'0');
    } else {
        out.extend_from_slice(&ds[..point as usize]);
        out.push(b'.');
        out.extend_from_slice(&ds[point as usize..]);
    }
    true
}
