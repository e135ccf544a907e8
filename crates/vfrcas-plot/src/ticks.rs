//! Axis ticks: "nice" steps (1, 2 or 5 times a power of ten), their values and labels.

use crate::svg::trim_zeros;

/// "Nice" tick values (steps of 1, 2 or 5 times a power of ten) inside `[min, max]`.
///
/// Returns an empty vector for non-finite input; equal bounds are padded first.
pub fn nice_ticks(min: f64, max: f64, target_count: usize) -> Vec<f64> {
    if !min.is_finite() || !max.is_finite() {
        return Vec::new();
    }
    let (lo, hi) = pad_zero(min.min(max), min.max(max));
    nice_step(hi - lo, target_count).map_or(Vec::new(), |step| ticks_in(lo, hi, step))
}

/// Multiples of `step` inside `[lo, hi]`, rounded to the step's decimals.
pub(crate) fn ticks_in(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let (first, last) = ((lo / step - 1e-9).ceil(), (hi / step + 1e-9).floor());
    if !(last - first).is_finite() || last - first > 10_000.0 {
        return Vec::new();
    }
    let scale = 10f64.powi((-(step.log10() + 1e-9).floor()).clamp(0.0, 300.0) as i32);
    let tick = |k: i64| ((first + k as f64) * step * scale).round() / scale;
    let clean = |v: f64| if v.abs() < step * 1e-6 { 0.0 } else { v };
    (0..=(last - first) as i64)
        .map(|k| clean(tick(k)))
        .collect()
}

pub(crate) fn nice_step(span: f64, target: usize) -> Option<f64> {
    if !span.is_finite() || span <= 0.0 {
        return None;
    }
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let f = [(1.5, 1.0), (3.0, 2.0), (7.0, 5.0)]
        .iter()
        .find(|(lim, _)| raw / mag < *lim);
    Some(f.map_or(10.0, |(_, f)| *f) * mag).filter(|s| s.is_finite() && *s > 0.0)
}

/// Widens a zero-width range by ±5 % of its magnitude (±1 around zero).
pub(crate) fn pad_zero(lo: f64, hi: f64) -> (f64, f64) {
    let mag = lo.abs().max(hi.abs());
    let pad = if mag > 0.0 { 0.05 * mag } else { 1.0 };
    if hi - lo > mag * 1e-12 {
        (lo, hi)
    } else {
        (lo - pad, hi + pad)
    }
}

/// Tick labels without float noise; exponent notation for huge or tiny values.
pub(crate) fn tick_labels(ticks: &[f64]) -> Vec<String> {
    let step = ticks
        .get(1)
        .zip(ticks.first())
        .map_or(1.0, |(b, a)| (b - a).abs());
    let max_abs = ticks.iter().fold(0.0f64, |a, t| a.max(t.abs()));
    let exp = max_abs >= 1e5 || (max_abs > 0.0 && max_abs < 1e-3);
    // Fewest decimals that represent every tick to well within one step.
    let tol = step.max(f64::MIN_POSITIVE) * 1e-3;
    let p = |d: i32| 10f64.powi(d);
    let exact = |d: i32| {
        ticks
            .iter()
            .all(|t| ((t * p(d)).round() / p(d) - t).abs() < tol)
    };
    let dec = (0..=15).find(|&d| exact(d)).unwrap_or(15) as usize;
    let label = |t: f64| {
        if t.abs() < step * 1e-6 {
            "0".to_string()
        } else if exp {
            let s = format!("{t:.3e}");
            let (mant, e) = s.split_once('e').unwrap_or((&s, "0"));
            format!("{}e{e}", trim_zeros(mant))
        } else {
            trim_zeros(&format!("{t:.dec$}")).to_string()
        }
    };
    ticks.iter().map(|&t| label(t)).collect()
}
