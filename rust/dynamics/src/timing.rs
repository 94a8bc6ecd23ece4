//! A small wall-clock timing harness for `contactgym bench`.
//!
//! Criterion (in `benches/`) is the statistically careful tool; this harness is
//! the quick one the Python CLI calls: it warms the closure up, then times each
//! call separately with [`std::time::Instant`] and reports the mean, the median
//! and the 99th percentile in microseconds.
//!
//! Each call is wrapped in [`std::hint::black_box`] so the optimizer cannot drop
//! work whose result is unused. The per-call overhead of `Instant::now()` (tens
//! of nanoseconds on Linux, vDSO `clock_gettime`) is included in every sample;
//! it is negligible against the microsecond-scale algorithms timed here.

use std::hint::black_box;
use std::time::{Duration, Instant};

/// Summary of per-call timings, in microseconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timing {
    /// Number of timed calls (warm-up calls excluded).
    pub n: usize,
    /// Mean time per call, µs.
    pub mean_us: f64,
    /// Median time per call, µs.
    pub median_us: f64,
    /// 99th percentile (nearest rank) of the time per call, µs.
    pub p99_us: f64,
}

/// Longest time spent warming up, as a fraction of `min_seconds`.
const WARMUP_FRACTION: f64 = 0.1;
/// Warm-up call count bounds: at least a few calls so caches and branch
/// predictors settle, at most this many so a slow closure is not run forever.
const WARMUP_MIN_CALLS: usize = 3;
const WARMUP_MAX_CALLS: usize = 10_000;
/// Upper bound on the number of samples kept, so memory stays bounded for
/// nanosecond-scale closures run for many seconds.
const MAX_SAMPLES: usize = 10_000_000;

/// Times `f`: warm-up, then at least `min_iters` timed calls and at least
/// `min_seconds` of timed calls (both conditions must hold; a bound of
/// `MAX_SAMPLES` calls ends the loop regardless). `min_iters` is raised to 1.
///
/// The warm-up runs `f` for about `WARMUP_FRACTION * min_seconds` (between
/// `WARMUP_MIN_CALLS` and `WARMUP_MAX_CALLS` calls). The sample vector is
/// allocated before timing starts, so the timed loop allocates nothing unless
/// it outgrows the estimate made from the warm-up.
pub fn time<F: FnMut()>(min_iters: usize, min_seconds: f64, mut f: F) -> Timing {
    let min_iters = min_iters.max(1);
    let min_seconds = if min_seconds.is_finite() { min_seconds.max(0.0) } else { 0.0 };

    // Warm-up, which also estimates the cost of one call.
    let warm_budget = Duration::from_secs_f64(WARMUP_FRACTION * min_seconds);
    let start = Instant::now();
    let mut warm_calls = 0usize;
    while warm_calls < WARMUP_MIN_CALLS || (warm_calls < WARMUP_MAX_CALLS && start.elapsed() < warm_budget) {
        black_box(&mut f)();
        warm_calls += 1;
    }
    let per_call = start.elapsed().as_secs_f64() / warm_calls as f64;

    let expected = if per_call > 0.0 { (min_seconds / per_call) as usize } else { min_iters };
    let capacity = expected.max(min_iters).saturating_add(16).min(MAX_SAMPLES);
    let mut samples: Vec<f64> = Vec::with_capacity(capacity);

    let budget = Duration::from_secs_f64(min_seconds);
    let begin = Instant::now();
    loop {
        let t0 = Instant::now();
        black_box(&mut f)();
        let dt = t0.elapsed();
        samples.push(dt.as_secs_f64() * 1e6);
        if samples.len() >= MAX_SAMPLES || (samples.len() >= min_iters && begin.elapsed() >= budget) {
            break;
        }
    }
    summarize(&mut samples)
}

/// Mean, median and nearest-rank 99th percentile of `samples` (µs); sorts them.
fn summarize(samples: &mut [f64]) -> Timing {
    let n = samples.len();
    assert!(n > 0, "summarize needs at least one sample");
    let mean = samples.iter().sum::<f64>() / n as f64;
    samples.sort_by(|a, b| a.total_cmp(b));
    let median = if n % 2 == 1 { samples[n / 2] } else { 0.5 * (samples[n / 2 - 1] + samples[n / 2]) };
    // Nearest rank: the smallest sample with at least 99 % of samples <= it.
    let rank = ((0.99 * n as f64).ceil() as usize).clamp(1, n);
    Timing { n, mean_us: mean, median_us: median, p99_us: samples[rank - 1] }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_of_known_samples() {
        let mut s: Vec<f64> = (1..=100).map(|k| k as f64).collect();
        s.reverse();
        let t = summarize(&mut s);
        assert_eq!(t.n, 100);
        assert!((t.mean_us - 50.5).abs() < 1e-12);
        assert!((t.median_us - 50.5).abs() < 1e-12);
        assert_eq!(t.p99_us, 99.0);

        let mut odd = vec![3.0, 1.0, 2.0];
        let t = summarize(&mut odd);
        assert_eq!(t.median_us, 2.0);
        assert_eq!(t.p99_us, 3.0);
    }

    #[test]
    fn honours_min_iters_and_min_seconds() {
        let mut calls = 0usize;
        let t = time(50, 0.0, || calls += 1);
        assert!(t.n >= 50);
        assert!(calls >= t.n + WARMUP_MIN_CALLS);

        let begin = Instant::now();
        let t = time(1, 0.02, || {
            black_box((0..100).sum::<u64>());
        });
        assert!(begin.elapsed().as_secs_f64() >= 0.02);
        assert!(t.n > 1);
    }

    #[test]
    fn measures_a_sleep() {
        // A 2 ms sleep takes at least 2 ms; the scheduler may add, never remove.
        let t = time(5, 0.0, || std::thread::sleep(Duration::from_millis(2)));
        assert_eq!(t.n, 5);
        assert!(t.median_us >= 2000.0, "median {} µs", t.median_us);
        assert!(t.mean_us >= 2000.0 && t.p99_us >= t.median_us);
    }
}
