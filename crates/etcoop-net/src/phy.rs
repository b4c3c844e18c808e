//! Radio physical-layer formulas used by the WLAN model: units, path loss, BPSK bit-error rate.
//!
//! - Power units: `P[mW] = 10^(P[dBm] / 10)`.
//! - Path loss (TrueTime 2.0's wireless model): received power `P_rx = P_tx / (d + 1)^a`
//!   (linear mW, `d` in m, exponent `a`, 3.5 by default); the `+1` keeps `P_rx <= P_tx`.
//! - BPSK over AWGN: `BER = Q(sqrt(2 SNR)) = ½ erfc(sqrt(SNR))`, with `SNR = S / (N0 + I)`
//!   (signal over noise floor plus the power of the other simultaneous transmitters). TrueTime
//!   writes the same quantity as `Q(sqrt(SNR_TT))` with `SNR_TT = 2S / (I_tot − S)`, `I_tot`
//!   being the total received power (signal included) and no noise floor, so with `N0 = 0` the
//!   two agree exactly.
//! - `erfc` is Numerical Recipes' `erfcc` Chebyshev fit, fractional error < 1.2e-7 everywhere.
//!
//! References: A. Cervin et al., *TrueTime 2.0 — Reference Manual*, Lund University, §"Wireless
//! networks"; J. G. Proakis, *Digital Communications*, 4th ed., §5.2 (BPSK error probability);
//! W. H. Press et al., *Numerical Recipes in C*, 2nd ed., §6.2 (`erfcc`).

/// dBm → mW.
pub fn dbm_to_mw(dbm: f64) -> f64 {
    10f64.powf(dbm / 10.0)
}

/// mW → dBm (`-inf` for 0).
pub fn mw_to_dbm(mw: f64) -> f64 {
    10.0 * mw.log10()
}

/// Received power (mW) at distance `d` (m) for transmit power `p_tx_mw` (mW) and path-loss
/// exponent `a`: `p_tx / (d + 1)^a`.
pub fn received_power_mw(p_tx_mw: f64, d: f64, a: f64) -> f64 {
    p_tx_mw / (d + 1.0).powf(a)
}

/// Complementary error function, Numerical Recipes `erfcc` (fractional error < 1.2e-7).
pub fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let ans = t * poly.exp();
    if x >= 0.0 {
        ans
    } else {
        2.0 - ans
    }
}

/// BPSK bit-error rate `½ erfc(sqrt(snr))` for a linear SNR (0.5 at SNR 0, 0 at SNR ∞).
pub fn bpsk_ber(snr: f64) -> f64 {
    if snr.is_infinite() {
        return 0.0;
    }
    0.5 * erfc(snr.max(0.0).sqrt())
}

/// BPSK bit-error rate of a signal `s_mw` against interference-plus-noise `i_mw` (both mW);
/// 0 when `i_mw <= 0` (no interference, no noise).
pub fn bpsk_ber_sinr(s_mw: f64, i_mw: f64) -> f64 {
    if i_mw <= 0.0 {
        0.0
    } else {
        bpsk_ber(s_mw / i_mw)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erfc_reference_values() {
        // erfc(0) = 1, erfc(0.5) = 0.4795001221869535, erfc(1) = 0.15729920705028513,
        // erfc(2) = 0.004677734981047266, erfc(3) = 2.209049699858544e-5
        let cases = [
            (0.0, 1.0),
            (0.5, 0.479_500_122_186_953_5),
            (1.0, 0.157_299_207_050_285_13),
            (2.0, 0.004_677_734_981_047_266),
            (3.0, 2.209_049_699_858_544e-5),
            (-1.0, 1.842_700_792_949_715),
        ];
        for (x, want) in cases {
            let got = erfc(x);
            assert!(
                ((got - want) / want).abs() < 2e-7,
                "erfc({x}) = {got}, want {want}"
            );
        }
    }

    #[test]
    fn units_and_path_loss() {
        assert!((dbm_to_mw(20.0) - 100.0).abs() < 1e-12);
        assert!((dbm_to_mw(-48.0) - 1.584_893_192_461_113_5e-5).abs() < 1e-18);
        assert!((mw_to_dbm(1.0)).abs() < 1e-15);
        // 100 mW at 9 m with a = 2: 100 / 10^2 = 1 mW
        assert!((received_power_mw(100.0, 9.0, 2.0) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn ber_limits() {
        assert_eq!(bpsk_ber(f64::INFINITY), 0.0);
        assert!((bpsk_ber(0.0) - 0.5).abs() < 1e-7);
        // equal-power collision: SNR 1 -> 0.5 erfc(1) = 0.0786
        assert!((bpsk_ber_sinr(1.0, 1.0) - 0.078_649_603_525_142_56).abs() < 1e-7);
        assert_eq!(bpsk_ber_sinr(1.0, 0.0), 0.0);
    }
}
