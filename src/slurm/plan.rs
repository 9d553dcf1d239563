//! Which runs each array task computes, and Slurm's time and memory formats.

use super::SlurmError;
use std::fmt;
use std::ops::Range;
use std::str::FromStr;

/// The split of a global run list of `total` runs into array tasks of `per_task` runs:
/// task k computes `[k N, min((k + 1) N, total))`, so every run belongs to exactly one task and
/// the tasks, in order, cover the list.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Plan {
    total: usize,
    per_task: usize,
}

impl Plan {
    /// `total` runs, `per_task` per task (both at least 1).
    pub fn new(total: usize, per_task: usize) -> Result<Plan, SlurmError> {
        if per_task == 0 {
            return Err(SlurmError::Option(
                "--runs-per-task 0: each array task needs at least 1 run".into(),
            ));
        }
        if total == 0 {
            return Err(SlurmError::Option("the run list is empty".into()));
        }
        Ok(Plan { total, per_task })
    }

    /// Runs in the global list.
    pub fn total(&self) -> usize {
        self.total
    }

    /// Runs per task (the last task may have fewer).
    pub fn per_task(&self) -> usize {
        self.per_task
    }

    /// Number of array tasks.
    pub fn tasks(&self) -> usize {
        self.total.div_ceil(self.per_task)
    }

    /// The runs of task `k` (`k < tasks()`).
    pub fn range(&self, k: usize) -> Range<usize> {
        let a = k * self.per_task;
        a..(a + self.per_task).min(self.total)
    }

    /// The runs of every task, in task order.
    pub fn ranges(&self) -> impl Iterator<Item = Range<usize>> + '_ {
        (0..self.tasks()).map(|k| self.range(k))
    }
}

/// A time limit in whole minutes, written the way Slurm reads it (`D-HH:MM:SS`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Minutes(pub u64);

impl Minutes {
    /// `seconds` rounded up to whole minutes.
    pub fn ceil_of_seconds(seconds: f64) -> Minutes {
        Minutes((seconds.max(0.0) / 60.0).ceil() as u64)
    }
}

impl fmt::Display for Minutes {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (d, h, m) = (self.0 / 1440, self.0 / 60 % 24, self.0 % 60);
        write!(f, "{d}-{h:02}:{m:02}:00")
    }
}

/// The forms of sbatch `--time`: `M`, `M:S`, `H:M:S`, `D-H`, `D-H:M`, `D-H:M:S`; seconds are
/// rounded up to a minute. Zero (Slurm's "no limit") is refused: a job set states its limit.
impl FromStr for Minutes {
    type Err = SlurmError;

    fn from_str(s: &str) -> Result<Minutes, SlurmError> {
        let bad = || {
            SlurmError::Option(format!(
                "--time '{s}': expected minutes, H:MM:SS or D-HH:MM:SS (a positive limit)"
            ))
        };
        let num = |t: &str| -> Result<u64, SlurmError> {
            if t.is_empty() || !t.bytes().all(|b| b.is_ascii_digit()) {
                return Err(bad());
            }
            t.parse().map_err(|_| bad())
        };
        let (days, rest) = match s.split_once('-') {
            Some((d, r)) => (Some(num(d)?), r),
            None => (None, s),
        };
        let parts: Vec<u64> = rest.split(':').map(num).collect::<Result<_, _>>()?;
        // Seconds, in the order Slurm reads each form.
        let secs = match (days, parts.as_slice()) {
            (None, [m]) => m * 60,
            (None, [m, s]) => m * 60 + s,
            (None, [h, m, s]) => h * 3600 + m * 60 + s,
            (Some(d), [h]) => d * 86400 + h * 3600,
            (Some(d), [h, m]) => d * 86400 + h * 3600 + m * 60,
            (Some(d), [h, m, s]) => d * 86400 + h * 3600 + m * 60 + s,
            _ => return Err(bad()),
        };
        if secs == 0 {
            return Err(bad());
        }
        Ok(Minutes(secs.div_ceil(60)))
    }
}

/// A memory request as sbatch `--mem` takes it: a positive integer with an optional unit
/// `K`, `M`, `G` or `T` (megabytes without one).
pub fn check_mem(s: &str) -> Result<(), SlurmError> {
    let digits = s.trim_end_matches(['K', 'M', 'G', 'T']);
    let ok = !digits.is_empty()
        && s.len() - digits.len() <= 1
        && digits.bytes().all(|b| b.is_ascii_digit())
        && digits.parse::<u64>().is_ok_and(|v| v > 0);
    if ok {
        Ok(())
    } else {
        Err(SlurmError::Option(format!(
            "--mem '{s}': expected a positive size such as 800M or 2G"
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tasks_cover_the_run_list_once_in_order() {
        for total in 1..30 {
            for per in 1..8 {
                let p = Plan::new(total, per).unwrap();
                let mut next = 0;
                for r in p.ranges() {
                    assert_eq!(r.start, next);
                    assert!(!r.is_empty() && r.len() <= per);
                    next = r.end;
                }
                assert_eq!(next, total);
                assert_eq!(p.ranges().count(), p.tasks());
            }
        }
        let p = Plan::new(80, 3).unwrap();
        assert_eq!(p.tasks(), 27);
        assert_eq!(p.range(26), 78..80);
    }

    #[test]
    fn zero_runs_per_task_is_refused() {
        let e = Plan::new(4, 0).unwrap_err().to_string();
        assert!(e.contains("--runs-per-task 0"), "{e}");
    }

    #[test]
    fn time_limits_read_and_write_as_slurm_does() {
        let m = |s: &str| s.parse::<Minutes>().map(|m| m.0);
        assert_eq!(m("90").unwrap(), 90);
        assert_eq!(m("1:30").unwrap(), 2); // minutes:seconds, rounded up
        assert_eq!(m("2:00:00").unwrap(), 120);
        assert_eq!(m("1-0").unwrap(), 1440);
        assert_eq!(m("1-2:30").unwrap(), 1440 + 150);
        assert_eq!(m("0-00:10:01").unwrap(), 11);
        for bad in ["", "0", "0:00:00", "1h", "-5", "1:2:3:4", "1-", "a-1", " 5"] {
            assert!(m(bad).is_err(), "{bad}");
        }
        assert_eq!(Minutes(1440 + 150).to_string(), "1-02:30:00");
        assert_eq!(Minutes(7).to_string(), "0-00:07:00");
        assert_eq!(Minutes::ceil_of_seconds(61.0), Minutes(2));
        for s in [Minutes(1), Minutes(59), Minutes(3000)] {
            assert_eq!(s.to_string().parse::<Minutes>().unwrap(), s);
        }
    }

    #[test]
    fn memory_requests_are_checked() {
        for ok in ["800M", "2G", "4096", "1T"] {
            check_mem(ok).unwrap();
        }
        for bad in ["", "0", "2GB", "G", "-1G", "1.5G", "2 G"] {
            assert!(check_mem(bad).is_err(), "{bad}");
        }
    }
}
