//! A pure time delay on a signal sampled at irregular times: linear interpolation between stored
//! samples at least `spacing` apart, in a buffer whose capacity is fixed when it is made, so
//! recording never allocates.

use std::collections::VecDeque;

/// The delay line.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DelayLine {
    delay: f64,
    spacing: f64,
    samples: VecDeque<(f64, f64)>,
}

impl DelayLine {
    /// A line delaying by `delay` seconds, storing samples at least `spacing` seconds apart.
    pub fn new(delay: f64, spacing: f64) -> Self {
        let capacity = if delay > 0.0 {
            (delay / spacing).ceil() as usize + 8
        } else {
            0
        };
        Self {
            delay,
            spacing,
            samples: VecDeque::with_capacity(capacity),
        }
    }

    /// The delay (s).
    pub fn delay(&self) -> f64 {
        self.delay
    }

    /// Store the signal's value `v` at time `t` (times increase); drops what is no longer needed.
    pub fn record(&mut self, t: f64, v: f64) {
        if self.delay <= 0.0 {
            return;
        }
        if self
            .samples
            .back()
            .is_some_and(|&(last, _)| t - last < self.spacing)
        {
            return;
        }
        while self.samples.len() >= 2 && self.samples[1].0 <= t - self.delay {
            self.samples.pop_front();
        }
        if self.samples.len() == self.samples.capacity() {
            self.samples.pop_front();
        }
        self.samples.push_back((t, v));
    }

    /// The signal `delay` seconds before `now`, given its value `now_v` now. Before any history
    /// exists the signal is taken as constant at its first value.
    pub fn value(&self, now: f64, now_v: f64) -> f64 {
        if self.delay <= 0.0 {
            return now_v;
        }
        let tq = now - self.delay;
        let points = self
            .samples
            .iter()
            .copied()
            .chain(std::iter::once((now, now_v)));
        let mut previous: Option<(f64, f64)> = None;
        for (t, v) in points {
            if t >= tq {
                return match previous {
                    Some((t0, v0)) if t > t0 => v0 + (v - v0) * (tq - t0) / (t - t0),
                    _ => v,
                };
            }
            previous = Some((t, v));
        }
        now_v
    }

    /// The stored samples, oldest first (for saving the state).
    pub fn samples(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.samples.iter().copied()
    }

    /// Replace the stored samples (restoring a saved state); at most the capacity is kept.
    pub fn set_samples(&mut self, samples: impl Iterator<Item = (f64, f64)>) {
        self.samples.clear();
        for s in samples {
            if self.samples.len() == self.samples.capacity() {
                self.samples.pop_front();
            }
            self.samples.push_back(s);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delays_a_sine_by_the_set_time() {
        let mut line = DelayLine::new(2e-3, 5e-5);
        let w = std::f64::consts::TAU * 50.0;
        let mut t = 0.0;
        let mut worst: f64 = 0.0;
        for k in 0..20_000 {
            t += if k % 3 == 0 { 3e-5 } else { 1e-4 };
            let v = (w * t).sin();
            line.record(t, v);
            if t > 0.01 {
                worst = worst.max((line.value(t, v) - (w * (t - 2e-3)).sin()).abs());
            }
        }
        assert!(worst < 1e-3, "worst error {worst}");
        assert!(line.samples.len() <= line.samples.capacity());
    }
}
