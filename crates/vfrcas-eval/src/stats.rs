//! Risk ratios with confidence intervals.

use serde::Serialize;

/// A risk ratio `(a / n1) / (b / n0)` with its 95 % confidence interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RiskRatio {
    /// The ratio; `None` when the reference (unequipped) count is zero.
    pub ratio: Option<f64>,
    /// Lower 95 % bound.
    pub low: Option<f64>,
    /// Upper 95 % bound.
    pub high: Option<f64>,
}

/// The risk ratio of `events` in `n` equipped encounters against `ref_events` in `ref_n`
/// unequipped ones, with the Katz log interval, `exp(ln RR +- 1.96 sqrt(1/a - 1/n1 + 1/b - 1/n0))`.
/// With zero equipped events the interval uses a = 0.5 (the usual continuity correction) and the
/// ratio is 0; with zero reference events there is no ratio.
pub fn risk_ratio(events: u64, n: u64, ref_events: u64, ref_n: u64) -> RiskRatio {
    if ref_events == 0 || n == 0 || ref_n == 0 {
        return RiskRatio {
            ratio: None,
            low: None,
            high: None,
        };
    }
    let (a, n1, b, n0) = (events as f64, n as f64, ref_events as f64, ref_n as f64);
    let ratio = (a / n1) / (b / n0);
    let a_c = if events == 0 { 0.5 } else { a };
    let se = (1.0 / a_c - 1.0 / n1 + 1.0 / b - 1.0 / n0).max(0.0).sqrt();
    let centre = ((a_c / n1) / (b / n0)).ln();
    RiskRatio {
        ratio: Some(ratio),
        low: Some(if events == 0 {
            0.0
        } else {
            (centre - 1.96 * se).exp()
        }),
        high: Some((centre + 1.96 * se).exp()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn katz_interval_by_hand() {
        // 10 of 1000 equipped, 100 of 1000 unequipped: RR 0.1; se = sqrt(1/10 - 1/1000 + 1/100 - 1/1000) = sqrt(0.108) = 0.32863
        let r = risk_ratio(10, 1000, 100, 1000);
        assert!((r.ratio.unwrap() - 0.1).abs() < 1e-12);
        assert!((r.low.unwrap() - 0.05250).abs() < 1e-4, "{r:?}");
        assert!((r.high.unwrap() - 0.19046).abs() < 1e-4, "{r:?}");
        assert_eq!(risk_ratio(3, 100, 0, 100).ratio, None);
        let z = risk_ratio(0, 1000, 50, 1000);
        assert_eq!((z.ratio, z.low), (Some(0.0), Some(0.0)));
        assert!(z.high.unwrap() > 0.0 && z.high.unwrap() < 1.0);
    }
}
