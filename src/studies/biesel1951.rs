//! The piston wave maker of first-order theory (Biésel & Suquet 1951; Dean &
//! Dalrymple 1991, §6.2): a piston of stroke `S` (the full excursion) and
//! period `T` in water of depth `d` makes waves of height
//! `H = S · 2(cosh 2kd − 1)/(sinh 2kd + 2kd)`, with `k` the root of the
//! dispersion relation `ω² = g k tanh kd`, `ω = 2π/T`; and the measures of a
//! wave gauge's record to compare with it: the mean crest-to-trough height
//! and the mean period over a window.

/// The wave number `k` (1/m) of the dispersion relation `ω² = g k tanh kd`,
/// by Newton's method from the deep-water guess.
pub fn wave_number(period: f64, depth: f64, gravity: f64) -> f64 {
    let omega = 2.0 * std::f64::consts::PI / period;
    let mut k = (omega * omega / gravity).max(omega / (gravity * depth).sqrt());
    for _ in 0..100 {
        let t = (k * depth).tanh();
        let f = gravity * k * t - omega * omega;
        let df = gravity * (t + k * depth * (1.0 - t * t));
        let step = f / df;
        k -= step;
        if step.abs() < 1e-15 * k {
            break;
        }
    }
    k
}

/// The wave height `H` (m) of a piston of stroke `S` (m), period `T` (s),
/// in water `d` (m) deep under gravity `g`.
pub fn wave_height(stroke: f64, period: f64, depth: f64, gravity: f64) -> f64 {
    let kd2 = 2.0 * wave_number(period, depth, gravity) * depth;
    stroke * 2.0 * (kd2.cosh() - 1.0) / (kd2.sinh() + kd2)
}

/// A gauge record's waves over a window: the mean height (crest to
/// trough) and the mean period, from the up-crossings of the record's mean.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Waves {
    /// The mean crest-to-trough height (m).
    pub height: f64,
    /// The mean time between up-crossings (s).
    pub period: f64,
    /// The whole waves counted.
    pub count: usize,
}

/// The waves of `(t, η)` samples with `from ≤ t ≤ to`: each whole wave runs
/// from an up-crossing of the window's mean level to the next; its height is
/// its highest less its lowest sample. `None` with fewer than one whole wave.
pub fn waves(record: &[(f64, f64)], from: f64, to: f64) -> Option<Waves> {
    let window: Vec<(f64, f64)> =
        record.iter().copied().filter(|&(t, e)| t >= from && t <= to && e.is_finite()).collect();
    if window.len() < 3 {
        return None;
    }
    let mean = window.iter().map(|w| w.1).sum::<f64>() / window.len() as f64;
    // Up-crossing times, linearly interpolated.
    let mut crossings = Vec::new();
    let mut at = Vec::new();
    for (k, pair) in window.windows(2).enumerate() {
        let ((t0, e0), (t1, e1)) = (pair[0], pair[1]);
        if e0 < mean && e1 >= mean {
            crossings.push(t0 + (t1 - t0) * (mean - e0) / (e1 - e0));
            at.push(k + 1);
        }
    }
    if crossings.len() < 2 {
        return None;
    }
    let count = crossings.len() - 1;
    let heights: f64 = at
        .windows(2)
        .map(|w| {
            let wave = &window[w[0]..w[1]];
            let high = wave.iter().map(|s| s.1).fold(f64::NEG_INFINITY, f64::max);
            let low = wave.iter().map(|s| s.1).fold(f64::INFINITY, f64::min);
            high - low
        })
        .sum();
    Some(Waves { height: heights / count as f64, period: (crossings[count] - crossings[0]) / count as f64, count })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The dispersion relation holds at the root; the height tends to the
    /// stroke in shallow water (H/S → kd) and to twice it in deep water.
    #[test]
    fn the_wave_maker_of_theory() {
        let (t, d, g) = (1.0, 0.25, 9.81);
        let k = wave_number(t, d, g);
        let omega = 2.0 * std::f64::consts::PI / t;
        assert!((g * k * (k * d).tanh() / (omega * omega) - 1.0).abs() < 1e-14);
        let ratio = wave_height(1.0, t, d, g);
        assert!(ratio > 0.0 && ratio < 2.0);
        let shallow = wave_height(1.0, 100.0, 0.1, g);
        let kd = wave_number(100.0, 0.1, g) * 0.1;
        assert!((shallow / kd - 1.0).abs() < 1e-3, "shallow: H/S = {shallow}, kd = {kd}");
        assert!((wave_height(1.0, 1.0, 50.0, g) - 2.0).abs() < 1e-9, "deep water: H = 2S");
    }

    /// A sampled sine is measured back: height 2a, its period.
    #[test]
    fn waves_of_a_sine() {
        let (a, period) = (0.01, 1.3);
        let record: Vec<(f64, f64)> = (0..4000)
            .map(|k| {
                let t = k as f64 * 0.002;
                (t, 0.25 + a * (2.0 * std::f64::consts::PI * t / period).sin())
            })
            .collect();
        let w = waves(&record, 1.0, 7.5).unwrap();
        assert_eq!(w.count, 4);
        assert!((w.height - 2.0 * a).abs() < 1e-6, "{w:?}");
        assert!((w.period / period - 1.0).abs() < 1e-4, "{w:?}");
        assert!(waves(&record[..10], 0.0, 1.0).is_none());
    }
}
