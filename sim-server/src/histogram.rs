//! A fixed-resolution histogram of durations, for step-start jitter and command latency.
//!
//! Samples are binned at 1 µs up to [`Histogram::RANGE_US`]; anything above goes into one overflow bin
//! (its percentile reports the exact maximum). Recording is O(1) and allocation-free, and a percentile is
//! one scan over the bins (~20 µs), so the real-time thread can report p50/p99 at 10 Hz without sorting.

/// Histogram of durations in microseconds.
#[derive(Debug, Clone)]
pub struct Histogram {
    bins: Vec<u32>,
    overflow: u64,
    count: u64,
    max_us: f64,
    sum_us: f64,
}

impl Default for Histogram {
    fn default() -> Self {
        Self::new()
    }
}

impl Histogram {
    /// Upper end of the 1 µs bins \[µs\]: 20 ms, two exchange intervals at 100 Hz.
    pub const RANGE_US: usize = 20_000;

    /// An empty histogram.
    pub fn new() -> Self {
        Self { bins: vec![0; Self::RANGE_US], overflow: 0, count: 0, max_us: 0.0, sum_us: 0.0 }
    }

    /// Record one sample \[µs\] (negative values count as 0).
    pub fn record_us(&mut self, us: f64) {
        let us = if us.is_finite() { us.max(0.0) } else { return };
        let bin = us as usize;
        if bin < Self::RANGE_US {
            self.bins[bin] += 1;
        } else {
            self.overflow += 1;
        }
        self.count += 1;
        self.sum_us += us;
        if us > self.max_us {
            self.max_us = us;
        }
    }

    /// Record a duration.
    pub fn record(&mut self, d: std::time::Duration) {
        self.record_us(d.as_secs_f64() * 1e6);
    }

    /// Number of samples.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// Largest sample \[µs\] (0 when empty).
    pub fn max_us(&self) -> f64 {
        self.max_us
    }

    /// Mean \[µs\] (0 when empty).
    pub fn mean_us(&self) -> f64 {
        if self.count == 0 {
            0.0
        } else {
            self.sum_us / self.count as f64
        }
    }

    /// The `q`-quantile (0..=1) \[µs\], to 1 µs: the upper edge of the bin holding the ⌈q·n⌉-th sample,
    /// capped at the maximum. 0 when empty.
    pub fn quantile_us(&self, q: f64) -> f64 {
        if self.count == 0 {
            return 0.0;
        }
        let rank = ((q.clamp(0.0, 1.0) * self.count as f64).ceil() as u64).max(1);
        let mut seen = 0u64;
        for (i, &n) in self.bins.iter().enumerate() {
            seen += n as u64;
            if seen >= rank {
                return ((i + 1) as f64).min(self.max_us);
            }
        }
        self.max_us
    }

    /// Forget every sample.
    pub fn clear(&mut self) {
        self.bins.iter_mut().for_each(|b| *b = 0);
        self.overflow = 0;
        self.count = 0;
        self.max_us = 0.0;
        self.sum_us = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_of_a_uniform_ramp_are_exact_to_one_microsecond() {
        // Samples 0.5, 1.5, ..., 999.5 µs: the exact q-quantile of this ramp is 1000·q µs; binning at 1 µs
        // reports the upper bin edge, so the error is below 1 µs.
        let mut h = Histogram::new();
        for i in 0..1000 {
            h.record_us(i as f64 + 0.5);
        }
        assert_eq!(h.count(), 1000);
        assert!((h.quantile_us(0.5) - 500.0).abs() <= 1.0, "{}", h.quantile_us(0.5));
        assert!((h.quantile_us(0.99) - 990.0).abs() <= 1.0, "{}", h.quantile_us(0.99));
        assert_eq!(h.max_us(), 999.5);
        assert!((h.mean_us() - 500.0).abs() < 1e-9);
    }

    #[test]
    fn overflow_samples_report_the_maximum() {
        let mut h = Histogram::new();
        h.record_us(10.0);
        h.record_us(50_000.0);
        assert_eq!(h.quantile_us(1.0), 50_000.0);
        assert_eq!(h.quantile_us(0.5), 11.0);
        h.clear();
        assert_eq!(h.count(), 0);
        assert_eq!(h.quantile_us(0.99), 0.0);
    }
}
