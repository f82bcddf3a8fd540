//! Axes a lecturer can point at: tick labels on every axis with a precision that
//! follows the grid step (never rounding noise printed as `0.000000000000`), a fixed
//! label width so stacked plots line up, and a minimum span from the quantity's
//! physical scale so a still machine is drawn still.

use egui_plot::{uniform_grid_spacer, GridInput, GridMark, Plot};
use std::ops::RangeInclusive;

/// Width of the y axis (pixels): wide enough for the longest label.
pub const Y_AXIS_WIDTH: f32 = 56.0;

/// A tick label at `value` for grid spacing `step`, right-aligned to a fixed width.
pub fn tick_label(value: f64, step: f64) -> String {
    let text = if value.abs() < 1e-6 * step.abs() {
        "0".to_string()
    } else if value.abs() >= 1e5 || step.abs() < 1e-4 {
        format!("{value:.1e}")
    } else {
        let decimals = (-step.abs().log10().floor()).clamp(0.0, 4.0) as usize;
        format!("{value:.decimals$}")
    };
    format!("{text:>8}")
}

fn fmt(mark: GridMark, _range: &RangeInclusive<f64>) -> String {
    tick_label(mark.value, mark.step_size)
        .trim_start()
        .to_string()
}

fn fmt_y(mark: GridMark, _range: &RangeInclusive<f64>) -> String {
    tick_label(mark.value, mark.step_size)
}

/// The smallest of 1, 2 or 5 times a power of ten at least `x`.
pub fn nice_step(x: f64) -> f64 {
    if !(x > 0.0 && x.is_finite()) {
        return 1.0;
    }
    let p = 10f64.powf(x.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .find(|s| *s >= x * (1.0 - 1e-12))
        .unwrap_or(10.0 * p)
}

/// Grid steps whose labelled one is about eight minimum spacings apart, so x labels
/// (which egui_plot shows only when 60 px apart) appear at 1-2-5 values.
fn x_steps(input: GridInput) -> [f64; 3] {
    let label = nice_step(7.6 * input.base_step_size);
    [label, label * 10.0, label * 100.0]
}

/// The same for y, whose labels egui_plot shows from 20 px apart (three spacings).
fn y_steps(input: GridInput) -> [f64; 3] {
    let label = nice_step(2.7 * input.base_step_size);
    [label, label * 10.0, label * 100.0]
}

/// The plot with tick labels on both axes and a fixed y-axis width.
pub fn with_ticks(plot: Plot<'_>) -> Plot<'_> {
    plot.x_axis_formatter(fmt)
        .x_grid_spacer(uniform_grid_spacer(x_steps))
        .y_axis_formatter(fmt_y)
        .y_grid_spacer(uniform_grid_spacer(y_steps))
        .y_axis_min_width(Y_AXIS_WIDTH)
        .show_axes([true, true])
}

/// `[lo, hi]` covering `[min, max]` and at least `min_half` either side of its centre.
pub fn span(min: f64, max: f64, min_half: f64) -> (f64, f64) {
    if !(min.is_finite() && max.is_finite()) || min > max {
        return (-min_half, min_half);
    }
    let c = 0.5 * (min + max);
    // 10 % more than the data, so markers at the extremes are not cut.
    let half = (0.55 * (max - min)).max(min_half);
    (c - half, c + half)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_follow_the_step_and_have_a_fixed_width() {
        assert_eq!(tick_label(0.25, 0.05).trim(), "0.25");
        assert_eq!(tick_label(2.0, 1.0).trim(), "2");
        assert_eq!(tick_label(1e-13, 0.01).trim(), "0");
        assert_eq!(tick_label(2.0, 10.0).trim(), "2");
        assert_eq!(tick_label(3e-5, 1e-5).trim(), "3.0e-5");
        assert_eq!(tick_label(150000.0, 50000.0).trim(), "1.5e5");
        for (v, s) in [(0.25, 0.05), (-12.5, 2.5), (0.0, 1.0)] {
            assert_eq!(tick_label(v, s).len(), 8);
        }
    }

    #[test]
    fn nice_steps_are_one_two_five() {
        assert_eq!(nice_step(0.13), 0.2);
        assert_eq!(nice_step(3.0), 5.0);
        assert_eq!(nice_step(6.0), 10.0);
        assert_eq!(nice_step(1.0), 1.0);
    }

    #[test]
    fn a_still_signal_gets_the_minimum_span() {
        assert_eq!(span(1e-13, 2e-13, 0.01), (1.5e-13 - 0.01, 1.5e-13 + 0.01));
        assert_eq!(span(-1.0, 3.0, 0.01), (1.0 - 2.2, 1.0 + 2.2));
        assert_eq!(span(f64::NAN, 1.0, 0.5), (-0.5, 0.5));
    }
}
