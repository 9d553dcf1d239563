//! Resource limits: a size read from a file or the command line (discs, runs, sample rows,
//! recorded steps) is checked against the memory it would need *before* anything is
//! allocated, so that an absurd size is a one-line error naming the size and the memory, not
//! an allocation abort (exit 134) or an out-of-memory kill hours later.
//!
//! The need is `count × bytes_each`, computed in 128-bit integers (no overflow), with
//! `bytes_each` a lower bound of what one item costs (the `size_of` of what is stored, or a
//! documented estimate for a simulated disc, [`DISC_BYTES`]). It is compared with the
//! machine's physical memory (`MemTotal` of `/proc/meminfo`; [`FALLBACK_BUDGET`] where that
//! cannot be read). A size that passes may still be too slow to be useful; the check is only
//! about what can be allocated at all.

use std::fmt;
use thiserror::Error;

/// Memory assumed when `/proc/meminfo` cannot be read (64 GiB).
pub const FALLBACK_BUDGET: u64 = 64 << 30;

/// Lower bound of the memory one simulated disc costs (bytes): its state arrays in the world
/// (~15 f64), about three contacts with their CCP rows (law, 3×6 Jacobian, gap term, impulses,
/// contact record: ~300 B each) and the neighbour grid. Measured RSS of `kneader prepare` is
/// well above this (see `notes/reliability.md`), so a refusal never hits a size that fits.
pub const DISC_BYTES: u64 = 1024;

/// A size that would need more memory than the machine has.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[error("{what} = {count}: needs about {} of memory, more than the {} this machine has", Bytes(*.need), Bytes(*.budget))]
pub struct LimitError {
    /// What the size counts (a command-line option or a file key, e.g. `--n (discs)`).
    pub what: String,
    /// The size.
    pub count: u128,
    /// Bytes it needs.
    pub need: u128,
    /// Bytes available.
    pub budget: u128,
}

/// Bytes, printed with a binary unit (`1.5 GiB`).
struct Bytes(u128);

impl fmt::Display for Bytes {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        const UNITS: [&str; 7] = ["B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
        let mut x = self.0 as f64;
        let mut u = 0;
        while x >= 1024.0 && u + 1 < UNITS.len() {
            x /= 1024.0;
            u += 1;
        }
        if u == 0 {
            write!(f, "{} B", self.0)
        } else {
            write!(f, "{x:.1} {}", UNITS[u])
        }
    }
}

/// The machine's physical memory in bytes (`MemTotal`), or [`FALLBACK_BUDGET`].
pub fn memory_budget() -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|s| {
            let line = s.lines().find(|l| l.starts_with("MemTotal:"))?;
            let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
            kib.checked_mul(1024)
        })
        .unwrap_or(FALLBACK_BUDGET)
}

/// Refuse `count` items of `bytes_each` bytes when they need more than [`memory_budget`].
pub fn check(what: &str, count: u128, bytes_each: u128) -> Result<(), LimitError> {
    check_against(what, count, bytes_each, memory_budget() as u128)
}

/// [`check`] against an explicit budget (bytes).
pub fn check_against(
    what: &str,
    count: u128,
    bytes_each: u128,
    budget: u128,
) -> Result<(), LimitError> {
    let need = count.saturating_mul(bytes_each);
    if need > budget {
        return Err(LimitError {
            what: what.to_string(),
            count,
            need,
            budget,
        });
    }
    Ok(())
}

/// Refuse a number of simulated discs that cannot fit ([`DISC_BYTES`] each).
pub fn check_discs(what: &str, n: usize) -> Result<(), LimitError> {
    check(what, n as u128, DISC_BYTES as u128)
}

/// Refuse `count` values of type `T` that cannot fit.
pub fn check_items<T>(what: &str, count: u128) -> Result<(), LimitError> {
    check(what, count, std::mem::size_of::<T>().max(1) as u128)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_what_does_not_fit_and_names_size_and_memory() {
        let e = check_against("--n (discs)", 99_999_999_999, 1024, 24 << 30).unwrap_err();
        assert_eq!(
            e.to_string(),
            "--n (discs) = 99999999999: needs about 93.1 TiB of memory, more than the 24.0 GiB this machine has"
        );
        assert!(check_against("x", 1000, 1024, 24 << 30).is_ok());
        // No overflow, whatever the count.
        assert!(check_against("x", u128::MAX, u128::MAX, 1).is_err());
        assert!(memory_budget() > 1 << 20);
    }
}
