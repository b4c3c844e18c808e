//! `trace::push_f64` writes exactly the bytes of `format!("{v}")`: random bit patterns, values
//! of every magnitude, crafted exact ties (where a half-even digit generator and `Display` would round differently), integers,
//! powers of two and ten, and the special values.
use etcoop_sim::trace::push_f64;

fn check(v: f64, buf: &mut zmij::Buffer, s: &mut Vec<u8>) -> bool {
    s.clear();
    push_f64(s, v, buf);
    let r = format!("{v}");
    assert_eq!(
        std::str::from_utf8(s).unwrap(),
        r,
        "{v:e} (bits {:#x})",
        v.to_bits()
    );
    true
}

#[test]
// The tie values are written exactly (x.25, x.125): they are the point of the test.
#[allow(clippy::excessive_precision)]
fn push_f64_is_display() {
    let mut buf = zmij::Buffer::new();
    let mut s = Vec::new();
    let mut x: u64 = 0x9E3779B97F4A7C15;
    let mut next = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    let mut n = 0u64;
    for _ in 0..250_000 {
        let b = next();
        n += check(f64::from_bits(b), &mut buf, &mut s) as u64;
        // Physical magnitudes, 1e-12 … 1e8.
        let u = (next() >> 11) as f64 / (1u64 << 53) as f64;
        let e = (next() % 21) as i32 - 12;
        n += check((u - 0.5) * 10f64.powi(e), &mut buf, &mut s) as u64;
        // Few-bit values (exact ties live here): a short odd mantissa times a power of two.
        let m = (next() % (1 << 20)) as f64;
        let p = (next() % 120) as i32 - 60;
        n += check(m * 2f64.powi(p), &mut buf, &mut s) as u64;
        n += check((next() % 1_000_000) as f64 * 0.01, &mut buf, &mut s) as u64;
    }
    // Ties found by the first comparison (half-even vs Display's half-up; found when the digits came from Ryū).
    for v in [
        1658206780088562.25,
        -1052730259603333.25,
        233115890514796.125,
        1.0 + 2f64.powi(-17),
        1.0 + 3.0 * 2f64.powi(-18),
        0.1,
        1e-7,
        1e21,
        1e22,
        123456789012345680.0,
        f64::MAX,
        f64::MIN_POSITIVE,
        5e-324,
        -0.0,
        0.0,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ] {
        n += check(v, &mut buf, &mut s) as u64;
    }
    for k in -300..300 {
        n += check(10f64.powi(k), &mut buf, &mut s) as u64;
        n += check(2f64.powi(k), &mut buf, &mut s) as u64;
        n += check(-(k as f64) * 0.37, &mut buf, &mut s) as u64;
    }
    println!("{n} values identical to Display");
}
