//! The UI's bounded history of a run, with min/max pyramids so that plots of long runs
//! cost the plot's pixel width, not the number of samples.
//!
//! Memory is bounded whatever the run's length or speed: past its capacity the
//! trajectory is thinned by two (older samples are kept at a lower rate rather than
//! dropped), and so is the section. Values are kept in full precision, so a moment of
//! the history is the exact state a run can continue from; the pyramids that plots read
//! are single precision.

use pendulab_core::sensing::Seen;
use pendulab_core::simulation::{SectionPoint, Switch, TrajectorySample, MAX_SWITCHES};

/// Plots never see a non-finite value.
fn finite_or_zero(v: f64) -> f64 {
    if v.is_finite() {
        v
    } else {
        0.0
    }
}

/// The recorded channels of a trajectory sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Channel {
    /// State entry `i` (CSV order).
    State(usize),
    /// The input (N or N m).
    Input,
    /// The reference for `q_a`.
    Reference,
    /// The external torque on the first unactuated joint (N m).
    Push,
    /// What the controller used for a state entry (its estimator's), with sensing set.
    Estimate(usize),
    /// The measurement in hand of a state entry, with sensing set.
    Measured(usize),
    /// The controller's command before the actuator, with sensing set.
    Command,
}

/// One channel's samples and its min/max pyramid (level k holds buckets of 2^k samples).
///
/// Appending updates only the buckets the new samples fall in, level by level from the
/// one below (twice the samples' number of min/max in all, not one per level each);
/// thinning by two drops the lowest level, since a bucket of 2^k kept samples lies
/// within the bucket of 2^(k+1) samples it came from (the envelope keeps the dropped
/// samples' extremes, so a spike never vanishes from a plot).
#[derive(Clone, Debug, Default)]
struct Series {
    values: Vec<f64>,
    levels: Vec<Vec<(f32, f32)>>,
}

impl Series {
    /// Append values and bring the pyramid up to date.
    fn extend(&mut self, values: impl IntoIterator<Item = f64>) {
        let from = self.values.len();
        self.values.extend(values);
        self.update(from);
    }

    /// Recompute the buckets that hold samples from index `from` on.
    fn update(&mut self, from: usize) {
        let n = self.values.len();
        if n <= from {
            return;
        }
        // Level k (buckets of 2^k samples) exists once there are more than 2^(k-1).
        let mut k = 1;
        while (1usize << (k - 1)) < n {
            if self.levels.len() < k {
                self.levels.push(Vec::new());
            }
            let (below, this) = self.levels.split_at_mut(k - 1);
            let level = &mut this[0];
            // A level made just now is filled from its first bucket.
            let first = (from >> k).min(level.len());
            let last = (n - 1) >> k;
            level.truncate(first);
            for b in first..=last {
                let bucket = if k == 1 {
                    let lo = b << 1;
                    let hi = (lo + 1).min(n - 1);
                    let (x, y) = (self.values[lo] as f32, self.values[hi] as f32);
                    (x.min(y), x.max(y))
                } else {
                    let child = &below[k - 2];
                    let (x, y) = (
                        child[2 * b],
                        child.get(2 * b + 1).copied().unwrap_or(child[2 * b]),
                    );
                    (x.0.min(y.0), x.1.max(y.1))
                };
                level.push(bucket);
            }
            k += 1;
        }
    }

    /// Keep every other sample; the pyramid follows without a rebuild.
    fn halve(&mut self) {
        halve(&mut self.values);
        if !self.levels.is_empty() {
            self.levels.remove(0);
        }
        // A level whose buckets would hold all the samples goes.
        let n = self.values.len();
        while !self.levels.is_empty() && (1usize << (self.levels.len() - 1)) >= n {
            self.levels.pop();
        }
    }

    /// Rebuild everything (after cutting the samples short).
    fn rebuild(&mut self) {
        self.levels.clear();
        self.update(0);
    }

    fn bytes(&self) -> usize {
        self.values.capacity() * 8 + self.levels.iter().map(|l| l.capacity() * 8).sum::<usize>()
    }
}

/// Keep every other element.
fn halve<T>(v: &mut Vec<T>) {
    let mut i = 0;
    v.retain(|_| {
        i += 1;
        i % 2 == 1
    });
}

/// The run's samples and section points, bounded.
#[derive(Clone, Debug)]
pub struct History {
    t: Vec<f64>,
    series: Vec<Series>,
    n_state: usize,
    /// The section points held (every one, until there are more than the capacity).
    pub section: Vec<SectionPoint>,
    capacity: usize,
    section_capacity: usize,
    /// How many times the trajectory was thinned.
    pub thinned: u32,
    /// How many times the section was thinned.
    pub section_thinned: u32,
    /// A swing-up's switches between swinging and catching (the first
    /// [`MAX_SWITCHES`]).
    pub switches: Vec<Switch>,
}

impl Default for History {
    fn default() -> Self {
        Self::new(2)
    }
}

/// Samples held before thinning (about 80 MB with the pyramids at three degrees of
/// freedom, 65 MB at two).
pub const CAPACITY: usize = 1 << 19;
/// Samples a headless app (screenshots, recordings, tests) holds before thinning.
pub const HEADLESS_CAPACITY: usize = 1 << 17;
/// Section points held before thinning.
pub const SECTION_CAPACITY: usize = 1 << 14;

impl History {
    /// An empty history for a machine with `dof` degrees of freedom.
    pub fn new(dof: usize) -> Self {
        Self::with_capacity(dof, CAPACITY, SECTION_CAPACITY)
    }

    /// A history that thins itself beyond `capacity` samples and `section` points.
    pub fn with_capacity(dof: usize, capacity: usize, section: usize) -> Self {
        let n_state = 2 * dof;
        Self {
            t: Vec::new(),
            // The machine's channels, then the estimate's and the measurement's (empty
            // until a run with sensing fills them).
            series: vec![Series::default(); 3 * n_state + 4],
            n_state,
            section: Vec::new(),
            capacity: capacity.max(16),
            section_capacity: section.max(16),
            thinned: 0,
            section_thinned: 0,
            switches: Vec::new(),
        }
    }

    /// Forget everything (keeping the machine's size).
    pub fn clear(&mut self) {
        *self = Self::with_capacity(self.n_state / 2, self.capacity, self.section_capacity);
    }

    /// Entries of the state.
    pub fn n_state(&self) -> usize {
        self.n_state
    }

    fn index(&self, c: Channel) -> usize {
        match c {
            Channel::State(i) => i.min(self.n_state - 1),
            Channel::Input => self.n_state,
            Channel::Reference => self.n_state + 1,
            Channel::Push => self.n_state + 2,
            Channel::Estimate(i) => self.n_state + 3 + i.min(self.n_state - 1),
            Channel::Measured(i) => 2 * self.n_state + 3 + i.min(self.n_state - 1),
            Channel::Command => 3 * self.n_state + 3,
        }
    }

    /// Number of samples held.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Is the history empty?
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Time of the first and last sample held.
    pub fn time_span(&self) -> Option<(f64, f64)> {
        Some((*self.t.first()?, *self.t.last()?))
    }

    /// Bytes held (for the memory figures).
    pub fn bytes(&self) -> usize {
        self.t.capacity() * 8
            + self.series.iter().map(Series::bytes).sum::<usize>()
            + self.section.capacity() * std::mem::size_of::<SectionPoint>()
    }

    /// Append samples.
    /// Has the run shown what its controller saw (sensing set at some point)?
    pub fn has_seen(&self) -> bool {
        !self.series[self.n_state + 3].values.is_empty()
    }

    pub fn extend(&mut self, samples: &[TrajectorySample], seen: &[Seen]) {
        let n = self.n_state;
        let seen = if seen.len() == samples.len() {
            seen
        } else {
            &[]
        };
        if !seen.is_empty() && !self.has_seen() && !self.t.is_empty() {
            // Sensing fitted during the run: before it the controller had the truth.
            for i in 0..n {
                let past = self.series[i].values.clone();
                self.series[n + 3 + i].extend(past.iter().copied());
                self.series[2 * n + 3 + i].extend(past);
            }
            let inputs = self.series[n].values.clone();
            self.series[3 * n + 3].extend(inputs);
        }
        let tracking = self.has_seen() || !seen.is_empty();
        // Plots never see a non-finite value.
        let finite = |s: &&TrajectorySample| {
            s.state.as_slice()[..n].iter().all(|v| v.is_finite())
                && s.input.is_finite()
                && s.reference.is_finite()
                && s.push.is_finite()
        };
        let mut rest = samples;
        while !rest.is_empty() {
            // Up to the capacity, then thin, then the rest.
            let room = (self.capacity + 1).saturating_sub(self.t.len()).max(1);
            let (now, later) = rest.split_at(room.min(rest.len()));
            rest = later;
            let offset = samples.len() - rest.len() - now.len();
            let kept_at: Vec<usize> = (0..now.len()).filter(|&k| finite(&&now[k])).collect();
            let kept: Vec<&TrajectorySample> = kept_at.iter().map(|&k| &now[k]).collect();
            if tracking {
                for i in 0..n {
                    // Without sensing now the controller has the truth again.
                    let at = |k: usize, f: fn(&Seen) -> &pendulab_core::State| {
                        seen.get(offset + k).map_or(now[k].state[i], |s| f(s)[i])
                    };
                    let est: Vec<f64> = kept_at.iter().map(|&k| at(k, |s| &s.estimate)).collect();
                    let meas: Vec<f64> = kept_at.iter().map(|&k| at(k, |s| &s.measured)).collect();
                    self.series[n + 3 + i].extend(est.into_iter().map(finite_or_zero));
                    self.series[2 * n + 3 + i].extend(meas.into_iter().map(finite_or_zero));
                }
                let cmd: Vec<f64> = kept_at
                    .iter()
                    .map(|&k| seen.get(offset + k).map_or(now[k].input, |s| s.command))
                    .collect();
                self.series[3 * n + 3].extend(cmd.into_iter().map(finite_or_zero));
            }
            self.t.extend(kept.iter().map(|s| s.t));
            for i in 0..n {
                self.series[i].extend(kept.iter().map(|s| s.state[i]));
            }
            self.series[n].extend(kept.iter().map(|s| s.input));
            self.series[n + 1].extend(kept.iter().map(|s| s.reference));
            self.series[n + 2].extend(kept.iter().map(|s| s.push));
            if self.t.len() > self.capacity {
                self.thin();
            }
        }
    }

    /// Append section points.
    pub fn extend_section(&mut self, points: &[SectionPoint]) {
        for p in points {
            self.section.push(*p);
            if self.section.len() > self.section_capacity {
                let last = *self.section.last().expect("not empty");
                halve(&mut self.section);
                if self.section.last() != Some(&last) {
                    self.section.push(last);
                }
                self.section_thinned += 1;
            }
        }
    }

    /// Append switches.
    pub fn extend_switches(&mut self, switches: &[Switch]) {
        let room = MAX_SWITCHES.saturating_sub(self.switches.len());
        self.switches.extend(switches.iter().take(room));
    }

    /// Keep every other sample.
    fn thin(&mut self) {
        halve(&mut self.t);
        for s in &mut self.series {
            s.halve();
        }
        self.thinned += 1;
    }

    /// The index of the sample nearest to `t`.
    pub fn index_at(&self, t: f64) -> Option<usize> {
        if self.t.is_empty() {
            return None;
        }
        let i = self.t.partition_point(|&x| x < t);
        Some(if i == 0 {
            0
        } else if i == self.t.len() || t - self.t[i - 1] <= self.t[i] - t {
            i - 1
        } else {
            i
        })
    }

    /// The time of sample `i`.
    pub fn time(&self, i: usize) -> f64 {
        self.t[i]
    }

    /// The value of `channel` at sample `i`.
    pub fn value(&self, channel: Channel, i: usize) -> f64 {
        self.series[self.index(channel)].values[i]
    }

    /// The exact state held at sample `i`.
    pub fn state_at(&self, i: usize) -> pendulab_core::State {
        let mut x = pendulab_core::State::zeros();
        for (j, v) in x.iter_mut().enumerate().take(self.n_state) {
            *v = self.series[j].values[i];
        }
        x
    }

    /// Forget every sample and section point at or after `t` (a branch from `t`).
    pub fn truncate_from(&mut self, t: f64) {
        let keep = self.t.partition_point(|&x| x < t);
        self.t.truncate(keep);
        for s in &mut self.series {
            s.values.truncate(keep);
            s.rebuild();
        }
        self.section.retain(|p| p.t < t);
        self.switches.retain(|s| s.t < t);
    }

    /// The samples of `channel` in `[t0, t1]`, reduced to about `columns` min/max pairs.
    pub fn decimated(&self, channel: Channel, t0: f64, t1: f64, columns: usize) -> Vec<[f64; 2]> {
        let i0 = self.t.partition_point(|&t| t < t0);
        let i1 = self.t.partition_point(|&t| t <= t1);
        if i1 <= i0 {
            return Vec::new();
        }
        let series = &self.series[self.index(channel)];
        let n = i1 - i0;
        let columns = columns.max(1);
        if n <= 2 * columns {
            return (i0..i1).map(|i| [self.t[i], series.values[i]]).collect();
        }
        // The level whose buckets give at most one per column (two points each).
        let k = ((n as f64 / columns as f64).log2().ceil()).max(0.0) as usize;
        let k = k.min(series.levels.len());
        if k == 0 {
            return (i0..i1).map(|i| [self.t[i], series.values[i]]).collect();
        }
        let level = &series.levels[k - 1];
        let (b0, b1) = (i0 >> k, (i1 - 1) >> k);
        let mut out = Vec::with_capacity(2 * (b1 - b0 + 1));
        let last = b1.min(level.len() - 1);
        for (b, &(lo, hi)) in level.iter().enumerate().take(last + 1).skip(b0) {
            let start = (b << k).max(i0);
            let end = ((b << k) + (1 << k) - 1).min(i1 - 1);
            // The envelope in the order the trace goes: a falling stretch from its high
            // to its low. Always low then high drew a falling trace as a sawtooth, thick
            // and dashed-looking, beside a thin rising one.
            if series.values[start] > series.values[end] {
                out.push([self.t[start], hi as f64]);
                out.push([self.t[end], lo as f64]);
            } else {
                out.push([self.t[start], lo as f64]);
                out.push([self.t[end], hi as f64]);
            }
        }
        out
    }

    /// The held samples as `(t, values)` with the channels in CSV order.
    pub fn samples(&self) -> impl Iterator<Item = (f64, Vec<f64>)> + '_ {
        let machine = &self.series[..self.n_state + 3];
        (0..self.t.len()).map(move |i| (self.t[i], machine.iter().map(|s| s.values[i]).collect()))
    }

    /// The last value of a channel.
    pub fn last(&self, channel: Channel) -> Option<f64> {
        self.series[self.index(channel)].values.last().copied()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pendulab_core::model::state;

    fn sample(t: f64, theta: f64) -> TrajectorySample {
        TrajectorySample {
            t,
            state: state(&[0.0, 0.0, theta, 0.0]),
            input: 0.0,
            reference: 0.0,
            push: 0.0,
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
        h.extend(&samples, &[]);
        let pts = h.decimated(Channel::State(2), 0.0, 100.0, 500);
        assert!(pts.len() <= 2 * 1100, "{} points", pts.len());
        let max = pts.iter().map(|p| p[1]).fold(f64::MIN, f64::max);
        let min = pts.iter().map(|p| p[1]).fold(f64::MAX, f64::min);
        assert!(
            (max - (5.0 + (54.321f64 * 3.0).sin())).abs() < 1e-6,
            "spike kept: {max}"
        );
        assert!((min + 1.0).abs() < 1e-3);
        assert!(pts.windows(2).all(|w| w[1][0] >= w[0][0]), "in time order");
        // A short window is drawn from the raw samples.
        let raw = h.decimated(Channel::State(2), 10.0, 10.1, 500);
        assert_eq!(raw.len(), 101);
    }

    #[test]
    fn a_steep_trace_is_drawn_as_it_goes_on_both_slopes() {
        // A fast fall then a fast rise: decimated, each stretch stays monotonic (no
        // sawtooth back and forth inside a column, which drew a falling trace thick).
        let mut h = History::default();
        let samples: Vec<_> = (0..100_000)
            .map(|i| {
                let t = i as f64 * 1e-3;
                sample(t, (t - 50.0).abs())
            })
            .collect();
        h.extend(&samples, &[]);
        let pts = h.decimated(Channel::State(2), 0.0, 100.0, 300);
        assert!(pts.len() < 1000);
        let fall: Vec<[f64; 2]> = pts.iter().copied().filter(|p| p[0] < 49.5).collect();
        let rise: Vec<[f64; 2]> = pts.iter().copied().filter(|p| p[0] > 50.5).collect();
        assert!(
            fall.windows(2).all(|w| w[1][1] <= w[0][1]),
            "the fall zig-zags"
        );
        assert!(
            rise.windows(2).all(|w| w[1][1] >= w[0][1]),
            "the rise zig-zags"
        );
    }

    #[test]
    fn history_is_bounded_and_thins_instead_of_dropping() {
        let mut h = History::with_capacity(2, 1000, 100);
        let samples: Vec<_> = (0..5000).map(|i| sample(i as f64, i as f64)).collect();
        for chunk in samples.chunks(100) {
            h.extend(chunk, &[]);
        }
        assert!(h.len() <= 1000);
        assert!(h.thinned >= 2);
        // The oldest sample is still there (thinned keeps the first of each pair).
        assert_eq!(h.samples().next().unwrap().0, 0.0);
        let pts = h.decimated(Channel::State(2), 0.0, 5000.0, 100);
        let max = pts.iter().map(|p| p[1]).fold(f64::MIN, f64::max);
        assert!(max >= 4900.0);
    }

    #[test]
    fn the_section_is_bounded_too_and_keeps_its_latest_point() {
        let mut h = History::with_capacity(2, 1000, 64);
        let points: Vec<SectionPoint> = (0..1000)
            .map(|k| SectionPoint {
                k,
                t: k as f64,
                state: state(&[0.0, 0.0, 0.1, 0.0]),
                eta_error_q: 0.1,
                decision: None,
            })
            .collect();
        h.extend_section(&points);
        assert!(h.section.len() <= 65, "{}", h.section.len());
        assert_eq!(h.section.last().unwrap().k, 999);
        assert_eq!(h.section[0].k, 0);
        assert!(h.section.windows(2).all(|w| w[0].k < w[1].k));
    }

    #[test]
    fn states_are_exact_and_a_branch_drops_what_follows() {
        let mut h = History::default();
        let samples: Vec<_> = (0..1000)
            .map(|i| sample(i as f64 * 1e-3, 0.1 + i as f64 * 1e-9))
            .collect();
        h.extend(&samples, &[]);
        let i = h.index_at(0.5).unwrap();
        assert_eq!(h.time(i), 0.5);
        assert_eq!(h.state_at(i), samples[500].state, "full precision");
        h.truncate_from(0.5);
        assert_eq!(h.len(), 500);
        assert_eq!(h.time_span(), Some((0.0, 0.499)));
        // The pyramids were rebuilt on what is left.
        let d = h.decimated(Channel::State(2), 0.0, 1.0, 10);
        assert!(
            !d.is_empty() && d.len() <= 40 && d.iter().all(|p| p[0] < 0.5),
            "{d:?}"
        );
    }

    #[test]
    fn the_pyramid_grown_in_chunks_equals_one_built_at_once_and_thinning_keeps_envelopes() {
        let values: Vec<f64> = (0..5000)
            .map(|i| ((i * 7919) % 1013) as f64 - 500.0)
            .collect();
        let mut chunked = Series::default();
        let mut start = 0;
        for (k, len) in [1usize, 2, 3, 700, 1, 1290, 3003].iter().enumerate() {
            let end = (start + len).min(values.len());
            chunked.extend(values[start..end].iter().copied());
            start = end;
            let mut whole = Series::default();
            whole.extend(values[..end].iter().copied());
            assert_eq!(chunked.levels, whole.levels, "after chunk {k}");
        }
        // Every bucket of every level is the min and max of its samples.
        for (k, level) in chunked.levels.iter().enumerate() {
            let size = 1usize << (k + 1);
            for (b, &(lo, hi)) in level.iter().enumerate() {
                let part = &values[b * size..((b + 1) * size).min(values.len())];
                let min = part.iter().copied().fold(f64::INFINITY, f64::min) as f32;
                let max = part.iter().copied().fold(f64::NEG_INFINITY, f64::max) as f32;
                assert_eq!((lo, hi), (min, max), "level {k} bucket {b}");
            }
        }
        // After thinning, each bucket still covers the kept samples it holds.
        chunked.halve();
        let kept = &chunked.values;
        for (k, level) in chunked.levels.iter().enumerate() {
            let size = 1usize << (k + 1);
            assert_eq!(level.len(), kept.len().div_ceil(size), "level {k}");
            for (b, &(lo, hi)) in level.iter().enumerate() {
                for v in &kept[b * size..((b + 1) * size).min(kept.len())] {
                    assert!(lo <= *v as f32 && *v as f32 <= hi, "level {k} bucket {b}");
                }
            }
        }
    }

    #[test]
    fn non_finite_samples_never_reach_the_plots() {
        let mut h = History::default();
        h.extend(
            &[
                sample(0.0, 0.1),
                sample(0.001, f64::NAN),
                sample(0.002, 0.2),
            ],
            &[],
        );
        assert_eq!(h.len(), 2);
        assert!(h.samples().all(|(_, v)| v.iter().all(|x| x.is_finite())));
    }
}
