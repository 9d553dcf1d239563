//! The strain signal of periodic kneading at constant volume.
//!
//! Natural (logarithmic) strains with respect to the square of the same area `L_0² = L_x L_y`:
//! `ε_x = ln(L_x / L_0)`, `ε_y = ln(L_y / L_0) = −ε_x` (so the area is constant by construction).
//! The rate is `ε̇_x = −ε̇_y = ±1` (the paper's time unit is `1/|ε̇|`), switching at `ε_x = ±A_n`.
//! One period is `T = 4 A_n`. With the phase `φ = t mod T ∈ [0, T)`:
//!
//! ```text
//!   ε_x(t) = A_n − φ            for φ ∈ [0, T/2]     (x shrinks, y grows)
//!   ε_x(t) = −A_n + (φ − T/2)   for φ ∈ [T/2, T)     (x grows, y shrinks)
//!   L_x(t) = L_0 e^{ε_x(t)},   L_y(t) = L_0 e^{−ε_x(t)}
//! ```
//!
//! so `ε_x(0) = +A_n` (the compacted ballistic rectangle, `L_x/L_y = e^{2A_n}`) and
//! `ε_x(−T/4) = 0` rising (the square DLA sample reaches `+A_n` at `t = 0`). Both preparations
//! therefore follow the same periodic signal from `t = 0` on (paper, Fig. 3 caption).
//!
//! **Strain measure of the amplitude.** The rate is always logarithmic (the paper: "constant
//! logarithmic strain rate"); the measure only says what the amplitude `A` means:
//! - [`StrainMeasure::Natural`] (default): `A_n = A`, switching at `L_x/L_0 = e^{±A}`;
//! - [`StrainMeasure::Engineering`]: the longer side reaches `(1 + A) L_0` at each extreme
//!   (`L_x = (1+A) L_0` or `L_y = (1+A) L_0`), i.e. `A_n = ln(1 + A)`; symmetric in x and y and at
//!   constant area.

use std::fmt;
use std::str::FromStr;
use thiserror::Error;

/// Bad signal parameters.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SignalError {
    /// The amplitude is not finite, not positive, or so large that the box degenerates.
    #[error(
        "strain amplitude {0} must be finite and in (0, 2] (natural strain; 2 means L_x/L_y = e^4)"
    )]
    Amplitude(f64),
    /// An unknown measure name.
    #[error("unknown strain measure '{0}' (choose one of: natural, engineering)")]
    Measure(String),
}

/// What the amplitude is measured in (written as its name in `experiment.toml`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StrainMeasure {
    /// Logarithmic strain `ln(L/L_0)`.
    #[default]
    Natural,
    /// Engineering strain `L/L_0 − 1` of the longer side.
    Engineering,
}

impl StrainMeasure {
    /// Stable name.
    pub fn as_str(self) -> &'static str {
        match self {
            StrainMeasure::Natural => "natural",
            StrainMeasure::Engineering => "engineering",
        }
    }
}

impl fmt::Display for StrainMeasure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for StrainMeasure {
    type Err = SignalError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "natural" => Ok(StrainMeasure::Natural),
            "engineering" => Ok(StrainMeasure::Engineering),
            _ => Err(SignalError::Measure(s.to_string())),
        }
    }
}

/// The periodic strain signal (rate 1, triangle wave in natural strain).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KneadSignal {
    /// Amplitude in natural strain `A_n` (the switching points are `ε_x = ±A_n`).
    pub amplitude: f64,
}

impl KneadSignal {
    /// The signal for amplitude `a` in `measure`. Errors on a non-finite, non-positive or
    /// absurd amplitude (natural amplitude above 2).
    pub fn new(a: f64, measure: StrainMeasure) -> Result<Self, SignalError> {
        if !(a.is_finite() && a > 0.0) {
            return Err(SignalError::Amplitude(a));
        }
        let an = match measure {
            StrainMeasure::Natural => a,
            StrainMeasure::Engineering => a.ln_1p(),
        };
        if an > 2.0 {
            return Err(SignalError::Amplitude(a));
        }
        Ok(KneadSignal { amplitude: an })
    }

    /// Period `T = 4 A_n` (time units 1/|ε̇|).
    pub fn period(&self) -> f64 {
        4.0 * self.amplitude
    }

    /// Natural strain `ε_x(t)` (any real t; periodic with period T).
    pub fn eps_x(&self, t: f64) -> f64 {
        let a = self.amplitude;
        let p = 4.0 * a;
        let phi = t.rem_euclid(p);
        if phi <= 2.0 * a {
            a - phi
        } else {
            -a + (phi - 2.0 * a)
        }
    }

    /// Strain rate `ε̇_x` at time t (+1 or −1; at a switching point the rate of the half period
    /// that starts there).
    pub fn rate_x(&self, t: f64) -> f64 {
        let phi = t.rem_euclid(self.period());
        if phi < 2.0 * self.amplitude {
            -1.0
        } else {
            1.0
        }
    }

    /// Box sides `(L_x, L_y)` at time t for a box of area `l0²`.
    pub fn lengths(&self, l0: f64, t: f64) -> (f64, f64) {
        let e = self.eps_x(t);
        (l0 * e.exp(), l0 * (-e).exp())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phases_match_the_paper() {
        let s = KneadSignal::new(0.36, StrainMeasure::Natural).unwrap();
        let t = s.period();
        assert!((t - 1.44).abs() < 1e-15);
        assert_eq!(s.eps_x(0.0), 0.36);
        assert!((s.eps_x(t / 2.0) + 0.36).abs() < 1e-15);
        assert!(s.eps_x(-t / 4.0).abs() < 1e-15);
        assert_eq!(s.rate_x(-t / 8.0), 1.0);
        assert_eq!(s.rate_x(t / 8.0), -1.0);
        assert!((s.eps_x(3.0 * t + 0.1) - s.eps_x(0.1)).abs() < 1e-13);
        let (lx, ly) = s.lengths(10.0, 0.0);
        assert!((lx / ly - (0.72f64).exp()).abs() < 1e-13);
    }

    #[test]
    fn engineering_amplitude_is_the_longer_side() {
        let s = KneadSignal::new(0.36, StrainMeasure::Engineering).unwrap();
        let (lx, _) = s.lengths(1.0, 0.0);
        assert!((lx - 1.36).abs() < 1e-14);
        let (_, ly) = s.lengths(1.0, s.period() / 2.0);
        assert!((ly - 1.36).abs() < 1e-14);
    }

    #[test]
    fn nonsense_amplitudes_are_refused() {
        for a in [0.0, -0.1, f64::NAN, f64::INFINITY, 3.0] {
            assert!(KneadSignal::new(a, StrainMeasure::Natural).is_err(), "{a}");
        }
        assert!("log".parse::<StrainMeasure>().is_err());
    }
}
