//! Flow through a plane channel from an inlet to an outlet: downstream of its
//! entrance length a uniform inflow of mean speed `U` between plates `D`
//! apart becomes plane Poiseuille flow, `u(s) = 6 U s (1 − s)` with
//! `s = y/D` (White, *Viscous Fluid Flow*, §3-3), whatever drives it.
//! A profile sampled from particles is compared row by row with that
//! parabola, and a series (the fluid's mass) by its spread.

/// A sampled profile against plane Poiseuille flow.
#[derive(Clone, Debug, PartialEq)]
pub struct ProfileComparison {
    /// The mean speed of the parabola fitted to the samples (least squares,
    /// `u ≈ 6 a s (1 − s)`), m/s.
    pub mean_speed: f64,
    /// The largest deviation of a row's mean from the parabola of the given
    /// mean speed, over the parabola's peak `1.5 U`.
    pub largest_deviation: f64,
    /// The root-mean-square of the same over the rows.
    pub rms_deviation: f64,
    /// The rows that held samples.
    pub rows: usize,
    /// Each such row's mean `(s, u)`.
    pub row_means: Vec<(f64, f64)>,
}

/// Compares samples `(s, u)`, `s = y/D ∈ (0, 1)`, averaged in `rows` equal
/// rows across the channel, with `u = 6 U s (1 − s)`; `None` without samples
/// or flow.
pub fn compare_with_poiseuille(
    samples: impl Iterator<Item = (f64, f64)>,
    rows: usize,
    mean_speed: f64,
) -> Option<ProfileComparison> {
    let mut sums = vec![(0.0, 0.0, 0usize); rows.max(1)];
    let (mut su, mut ss) = (0.0, 0.0);
    for (s, u) in samples.filter(|(s, u)| (0.0..1.0).contains(s) && u.is_finite()) {
        let shape = 6.0 * s * (1.0 - s);
        su += u * shape;
        ss += shape * shape;
        let row = &mut sums[((s * rows as f64) as usize).min(rows - 1)];
        (row.0, row.1, row.2) = (row.0 + s, row.1 + u, row.2 + 1);
    }
    let peak = 1.5 * mean_speed;
    if ss == 0.0 || peak == 0.0 {
        return None;
    }
    let row_means: Vec<(f64, f64)> =
        sums.iter().filter(|r| r.2 > 0).map(|&(s, u, n)| (s / n as f64, u / n as f64)).collect();
    let deviations: Vec<f64> =
        row_means.iter().map(|&(s, u)| (u - 6.0 * mean_speed * s * (1.0 - s)).abs() / peak.abs()).collect();
    let rows = deviations.len();
    Some(ProfileComparison {
        mean_speed: su / ss,
        largest_deviation: deviations.iter().copied().fold(0.0, f64::max),
        rms_deviation: (deviations.iter().map(|d| d * d).sum::<f64>() / rows as f64).sqrt(),
        rows,
        row_means,
    })
}

/// The spread `(max − min) / mean` of `values`; `None` if there are none or
/// their mean is 0.
pub fn spread(values: impl Iterator<Item = f64>) -> Option<f64> {
    let (mut lo, mut hi, mut sum, mut n) = (f64::INFINITY, f64::NEG_INFINITY, 0.0, 0usize);
    for v in values {
        (lo, hi, sum, n) = (lo.min(v), hi.max(v), sum + v, n + 1);
    }
    let mean = sum / n as f64;
    (n > 0 && mean != 0.0).then(|| (hi - lo) / mean.abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lattice(rows: usize, speed: impl Fn(f64) -> f64) -> impl Iterator<Item = (f64, f64)> {
        (0..rows).flat_map(move |k| {
            let s = (k as f64 + 0.5) / rows as f64;
            let u = speed(s);
            [(s, u), (s, u)]
        })
    }

    #[test]
    fn a_parabola_matches_and_a_plug_does_not() {
        let u = 2e-3;
        let exact = compare_with_poiseuille(lattice(20, |s| 6.0 * u * s * (1.0 - s)), 20, u).unwrap();
        assert!((exact.mean_speed / u - 1.0).abs() < 1e-12, "{exact:?}");
        assert!(exact.largest_deviation < 1e-12 && exact.rms_deviation < 1e-12);
        assert_eq!(exact.rows, 20);
        // 2% faster everywhere: the fit says so, the rows deviate by 2% of the peak at the centre.
        let fast = compare_with_poiseuille(lattice(20, |s| 1.02 * 6.0 * u * s * (1.0 - s)), 20, u).unwrap();
        assert!((fast.mean_speed / u - 1.02).abs() < 1e-12);
        let centre = 6.0 * 0.475 * 0.525 / 1.5 * 0.02;
        assert!((fast.largest_deviation - centre).abs() < 1e-12, "{fast:?}");
        // A plug flow of the same flux is 50% off the peak at the centre.
        let plug = compare_with_poiseuille(lattice(20, |_| u), 20, u).unwrap();
        assert!(plug.largest_deviation > 0.3, "{plug:?}");
        assert!(compare_with_poiseuille(lattice(20, |_| 0.0), 20, 0.0).is_none());
        assert!(compare_with_poiseuille(std::iter::empty(), 20, u).is_none());
    }

    #[test]
    fn the_spread_is_the_range_over_the_mean() {
        let s = spread([1.0, 1.02, 0.98, 1.0].into_iter()).unwrap();
        assert!((s - 0.04).abs() < 1e-12, "{s}");
        assert_eq!(spread(std::iter::empty()), None);
    }
}
