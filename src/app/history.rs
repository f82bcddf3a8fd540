//! The UI's bounded history of a run, with min/max pyramids so that plots of long runs
//! cost the plot's pixel width, not the number of samples.

use pendulab_core::simulation::{SectionPoint, TrajectorySample};

/// The recorded channels of a trajectory sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Channel {
    /// `s` (m).
    S = 0,
    /// `s'` (m/s).
    SDot,
    /// `theta` (rad).
    Theta,
    /// `theta'` (rad/s).
    ThetaDot,
    /// `F` (N).
    Force,
    /// `s_ref` (m).
    SRef,
    /// External torque (N m).
    Torque,
}

const CHANNELS: usize = 7;

/// One channel's samples and its min/max pyramid (level k holds buckets of 2^k samples).
#[derive(Clone, Debug, Default)]
struct Series {
    values: Vec<f32>,
    levels: Vec<Vec<(f32, f32)>>,
}

impl Series {
    fn push(&mut self, v: f32) {
        let i = self.values.len();
        self.values.push(v);
        let n = i + 1;
        // Level k (buckets of 2^k samples) exists once there are more than 2^(k-1).
        let mut k = 1;
        while (1usize << (k - 1)) < n {
            if self.levels.len() < k {
                // A new level starts with the samples already below it.
                let first = if k == 1 {
                    (self.values[0], self.values[0])
                } else {
                    self.levels[k - 2][0]
                };
                self.levels.push(vec![first]);
            }
            let level = &mut self.levels[k - 1];
            let idx = i >> k;
            if idx == level.len() {
                level.push((v, v));
            } else {
                let b = &mut level[idx];
                b.0 = b.0.min(v);
                b.1 = b.1.max(v);
            }
            k += 1;
        }
    }

    fn rebuild(&mut self) {
        let values = std::mem::take(&mut self.values);
        self.levels.clear();
        for v in values {
            self.push(v);
        }
    }
}

/// The run's samples (bounded: past `capacity`, the history is thinned by two, so older
/// samples are kept at a lower rate rather than dropped) and all its section points.
#[derive(Clone, Debug)]
pub struct History {
    t: Vec<f64>,
    series: [Series; CHANNELS],
    /// Every section point of the run.
    pub section: Vec<SectionPoint>,
    capacity: usize,
    /// How many times the history was thinned.
    pub thinned: u32,
}

impl Default for History {
    fn default() -> Self {
        Self::with_capacity(1 << 21)
    }
}

impl History {
    /// A history that thins itself beyond `capacity` samples.
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            t: Vec::new(),
            series: Default::default(),
            section: Vec::new(),
            capacity: capacity.max(16),
            thinned: 0,
        }
    }

    /// Forget everything.
    pub fn clear(&mut self) {
        let cap = self.capacity;
        *self = Self::with_capacity(cap);
    }

    /// Number of samples held.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Is the history empty?
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Time of the last sample.
    pub fn last_time(&self) -> Option<f64> {
        self.t.last().copied()
    }

    /// Append samples.
    pub fn extend(&mut self, samples: &[TrajectorySample]) {
        for s in samples {
            let values = [
                s.state[0], s.state[1], s.state[2], s.state[3], s.force, s.s_ref, s.torque,
            ];
            // Plots never see a non-finite value.
            if !values.iter().all(|v| v.is_finite()) {
                continue;
            }
            self.t.push(s.t);
            for (series, v) in self.series.iter_mut().zip(values) {
                series.push(v as f32);
            }
        }
        if self.t.len() > self.capacity {
            self.thin();
        }
    }

    /// Keep every other sample.
    fn thin(&mut self) {
        let keep = |v: &mut Vec<f64>| {
            let mut i = 0;
            v.retain(|_| {
                i += 1;
                i % 2 == 1
            })
        };
        keep(&mut self.t);
        for s in &mut self.series {
            let mut i = 0;
            s.values.retain(|_| {
                i += 1;
                i % 2 == 1
            });
            s.rebuild();
        }
        self.thinned += 1;
    }

    /// The samples of `channel` in `[t0, t1]`, reduced to about `columns` min/max pairs.
    pub fn decimated(&self, channel: Channel, t0: f64, t1: f64, columns: usize) -> Vec<[f64; 2]> {
        let i0 = self.t.partition_point(|&t| t < t0);
        let i1 = self.t.partition_point(|&t| t <= t1);
        if i1 <= i0 {
            return Vec::new();
        }
        let series = &self.series[channel as usize];
        let n = i1 - i0;
        let columns = columns.max(1);
        if n <= 2 * columns {
            return (i0..i1)
                .map(|i| [self.t[i], series.values[i] as f64])
                .collect();
        }
        // The level whose buckets give about one per column.
        let k = ((n / columns) as f64).log2().floor() as usize;
        let k = k.min(series.levels.len());
        if k == 0 {
            return (i0..i1)
                .map(|i| [self.t[i], series.values[i] as f64])
                .collect();
        }
        let level = &series.levels[k - 1];
        let (b0, b1) = (i0 >> k, (i1 - 1) >> k);
        let mut out = Vec::with_capacity(2 * (b1 - b0 + 1));
        let last = b1.min(level.len() - 1);
        for (b, &(lo, hi)) in level.iter().enumerate().take(last + 1).skip(b0) {
            let start = (b << k).max(i0);
            let end = ((b << k) + (1 << k) - 1).min(i1 - 1);
            out.push([self.t[start], lo as f64]);
            out.push([self.t[end], hi as f64]);
        }
        out
    }

    /// The held samples, for CSV export.
    pub fn samples(&self) -> impl Iterator<Item = [f64; 8]> + '_ {
        (0..self.t.len()).map(move |i| {
            let v = |c: usize| self.series[c].values[i] as f64;
            [self.t[i], v(0), v(1), v(2), v(3), v(4), v(5), v(6)]
        })
    }

    /// The last value of a channel.
    pub fn last(&self, channel: Channel) -> Option<f64> {
        self.series[channel as usize]
            .values
            .last()
            .map(|v| *v as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pendulab_core::model::State;

    fn sample(t: f64, theta: f64) -> TrajectorySample {
        TrajectorySample {
            t,
            state: State::new(0.0, 0.0, theta, 0.0),
            force: 0.0,
            s_ref: 0.0,
            torque: 0.0,
        }
    }

    #[test]
    fn decimation_keeps_the_extremes_and_bounds_the_points() {
        let mut h = History::default();
        let samples: Vec<_> = (0..100_000)
            .map(|i| {
                let t = i as f64 * 1e-3;
                sample(t, (t * 3.0).sin() + if i == 54_321 { 5.0 } else { 0.0 })
            })
            .collect();
        h.extend(&samples);
        let pts = h.decimated(Channel::Theta, 0.0, 100.0, 500);
        assert!(pts.len() <= 2 * 1100, "{} points", pts.len());
        let max = pts.iter().map(|p| p[1]).fold(f64::MIN, f64::max);
        let min = pts.iter().map(|p| p[1]).fold(f64::MAX, f64::min);
        assert!(
            (max - (5.0 + (54.321f64 * 3.0).sin()) as f32 as f64).abs() < 1e-6,
            "spike kept: {max}"
        );
        assert!((min + 1.0).abs() < 1e-3);
        assert!(pts.windows(2).all(|w| w[1][0] >= w[0][0]), "in time order");
        // A short window is drawn from the raw samples.
        let raw = h.decimated(Channel::Theta, 10.0, 10.1, 500);
        assert_eq!(raw.len(), 101);
    }

    #[test]
    fn history_is_bounded_and_thins_instead_of_dropping() {
        let mut h = History::with_capacity(1000);
        let samples: Vec<_> = (0..5000).map(|i| sample(i as f64, i as f64)).collect();
        for chunk in samples.chunks(100) {
            h.extend(chunk);
        }
        assert!(h.len() <= 1000);
        assert!(h.thinned >= 2);
        // The oldest sample is still there (thinned keeps the first of each pair).
        assert_eq!(h.samples().next().unwrap()[0], 0.0);
        let pts = h.decimated(Channel::Theta, 0.0, 5000.0, 100);
        let max = pts.iter().map(|p| p[1]).fold(f64::MIN, f64::max);
        assert!(max >= 4900.0);
    }

    #[test]
    fn non_finite_samples_never_reach_the_plots() {
        let mut h = History::default();
        h.extend(&[
            sample(0.0, 0.1),
            sample(0.001, f64::NAN),
            sample(0.002, 0.2),
        ]);
        assert_eq!(h.len(), 2);
        assert!(h.samples().all(|s| s.iter().all(|v| v.is_finite())));
    }
}
