//! Plain statistics on series of samples; missing samples are NaN and are skipped everywhere.
//!
//! - **Running mean** ([`smooth`]): centred over `w` samples (w odd), truncated at the ends:
//!   `x̄_i = mean{x_j : |j − i| ≤ ⌊w/2⌋, 0 ≤ j < n, x_j present}` (NaN if none is present).
//! - **Mean and standard error** ([`mean_se`]): `m = Σx/n`, `SE = s/√n` with `s` the sample
//!   standard deviation (`n − 1` in the variance); SE undefined (NaN) for n < 2.
//! - **RMS** ([`rms`]): `√(Σx²/n)`, NaN for an empty sequence.
//! - **Resampling** ([`resample`]): a period pattern given at the block centres
//!   `(k + 0.5)/M` is interpolated linearly, periodically, onto 100 phases `(i + 0.5)/100`
//!   (the common phase grid of verdict (d), whose ν have different M).

/// Centred running mean over `w` samples (w odd), truncated at the ends; missing (NaN) samples
/// are skipped (NaN if the window has none).
pub fn smooth(x: &[f64], w: usize) -> Vec<f64> {
    let h = w / 2;
    (0..x.len())
        .map(|i| {
            let (a, b) = (i.saturating_sub(h), (i + h + 1).min(x.len()));
            let (s, n) = x[a..b]
                .iter()
                .filter(|v| !v.is_nan())
                .fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
            if n == 0 { f64::NAN } else { s / n as f64 }
        })
        .collect()
}

/// Mean and standard error `s/√n` of values (SE NaN for n < 2); missing (NaN) values are
/// skipped.
pub fn mean_se(v: &[f64]) -> (f64, f64) {
    let v: Vec<f64> = v.iter().copied().filter(|x| !x.is_nan()).collect();
    let v = &v[..];
    let n = v.len() as f64;
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let m = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (m, f64::NAN);
    }
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

pub(super) fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for x in v {
        s += x * x;
        n += 1;
    }
    if n == 0 {
        f64::NAN
    } else {
        (s / n as f64).sqrt()
    }
}

/// Periodic linear interpolation of a pattern given at phases (k + 0.5)/M onto 100 points.
pub(super) fn resample(p: &[f64]) -> Vec<f64> {
    let m = p.len();
    (0..100)
        .map(|i| {
            let x = (i as f64 + 0.5) / 100.0 * m as f64 - 0.5;
            let k = x.floor();
            let f = x - k;
            let a = (k as i64).rem_euclid(m as i64) as usize;
            let b = (a + 1) % m;
            p[a] * (1.0 - f) + p[b] * f
        })
        .collect()
}
