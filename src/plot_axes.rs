//! Axes a lecturer can point at: tick labels on every axis with a precision that
//! follows the grid step (never rounding noise printed as `0.000000000000`), a fixed
//! label width so stacked plots line up, and a minimum span from the quantity's
//! physical scale so a still machine is drawn still.

use egui_plot::{uniform_grid_spacer, AxisHints, GridInput, GridMark, Plot};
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

/// A time axis's label at `value` for grid spacing `step`: plain seconds with the
/// step's decimals however long the run (`160012`, not `1.6e5` on every tick).
pub fn time_label(value: f64, step: f64) -> String {
    if value.abs() < 1e-6 * step.abs() {
        return "0".to_string();
    }
    if value.abs() >= 1e9 || step.abs() < 1e-4 {
        return format!("{value:.3e}");
    }
    let decimals = (-step.abs().log10().floor()).clamp(0.0, 4.0) as usize;
    format!("{value:.decimals$}")
}

fn fmt(mark: GridMark, _range: &RangeInclusive<f64>) -> String {
    time_label(mark.value, mark.step_size)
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

/// Label spacing of the x axis (points): egui_plot fades a label in over this range.
const X_LABELS: (f32, f32) = (44.0, 45.0);
/// The same for y: labels are fully drawn from 15 points apart.
const Y_LABELS: (f32, f32) = (14.0, 15.0);

/// Grid steps whose labelled one is the first 1-2-5 value at least `spacing` points
/// apart; `base` is egui_plot's smallest grid step (8 points, in data units).
fn steps(input: GridInput, spacing: f32) -> [f64; 3] {
    let label = nice_step(input.base_step_size * spacing as f64 / 8.0);
    [label, label * 10.0, label * 100.0]
}

fn x_steps(input: GridInput) -> [f64; 3] {
    steps(input, X_LABELS.1 + 20.0)
}

fn y_steps(input: GridInput) -> [f64; 3] {
    // Labels 15 to 38 points apart: a plot 60 points high still has two.
    let (lo, hi) = input.bounds;
    let s = steps(input, Y_LABELS.1);
    // A short plot of a large range keeps two labels at least (the wheel speed's
    // +-400, not `0` alone): the largest step of 1, 2, 2.5, 4 or 5 times a power of ten
    // that gives two.
    let count = |st: f64| (hi / st).floor() - (lo / st).ceil() + 1.0;
    if count(s[0]) >= 2.0 || hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        return s;
    }
    let p = 10f64.powf(s[0].log10().floor());
    for k in [p, p / 10.0, p / 100.0] {
        for m in [5.0, 4.0, 2.5, 2.0, 1.0] {
            let st = m * k;
            if st < s[0] && count(st) >= 2.0 {
                return [st, st * 10.0, st * 100.0];
            }
        }
    }
    s
}

/// The plot with tick labels on both axes (every labelled step drawn in full, never
/// faded to nothing) and a fixed y-axis width.
pub fn with_ticks(plot: Plot<'_>) -> Plot<'_> {
    plot.custom_x_axes(vec![AxisHints::new_x()
        .formatter(fmt)
        .label_spacing(X_LABELS.0..=X_LABELS.1)])
        .custom_y_axes(vec![AxisHints::new_y()
            .formatter(fmt_y)
            .label_spacing(Y_LABELS.0..=Y_LABELS.1)
            .min_thickness(Y_AXIS_WIDTH)])
        .x_grid_spacer(uniform_grid_spacer(x_steps))
        .y_grid_spacer(uniform_grid_spacer(y_steps))
        .show_axes([true, true])
}

/// Outline a plot drawn without its filled background (the live app's plots: on a
/// software rasteriser a fill is one more pass over every pixel of the plot).
pub fn frame(ui: &egui::Ui, rect: egui::Rect) {
    let stroke = ui.visuals().widgets.noninteractive.bg_stroke;
    ui.painter()
        .rect_stroke(rect, 0.0, stroke, egui::StrokeKind::Inside);
}

/// The labelled ticks a y axis of `height` points over `[lo, hi]` shows (tests).
pub fn y_labels(lo: f64, hi: f64, height: f32) -> Vec<f64> {
    let base = (hi - lo) / height as f64 * 8.0;
    let [step, ..] = y_steps(GridInput {
        bounds: (lo, hi),
        base_step_size: base,
    });
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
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
    fn a_short_plot_of_a_large_range_keeps_two_labels() {
        // The wheel speed: +-400 rad/s in a plot 50 points high.
        let labels = y_labels(-430.0, 430.0, 50.0);
        assert!(labels.len() >= 2, "{labels:?}");
        assert!(
            labels.contains(&400.0) && labels.contains(&-400.0),
            "{labels:?}"
        );
        // A plot tall enough keeps its 1-2-5 step (2: labels 20 points apart).
        let tall = y_labels(-10.0, 10.0, 200.0);
        assert_eq!(tall.len(), 11);
        assert!(tall.windows(2).all(|w| (w[1] - w[0] - 2.0).abs() < 1e-12));
    }

    #[test]
    fn a_long_runs_time_ticks_read_as_distinct_seconds() {
        let ticks: Vec<String> = [160000.0, 160002.0, 160004.0]
            .iter()
            .map(|t| time_label(*t, 2.0))
            .collect();
        assert_eq!(ticks, ["160000", "160002", "160004"]);
        assert_eq!(time_label(12.5, 0.5), "12.5");
        assert_eq!(time_label(0.0, 2.0), "0");
    }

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
    fn a_short_plot_of_a_large_range_still_labels_both_sides_of_zero() {
        // The reaction wheel's speed: limits at +-400 rad/s in a plot 70 points high
        // (its only label had been "0").
        let labels = y_labels(-440.0, 440.0, 70.0);
        assert!(labels.len() >= 3, "{labels:?}");
        assert!(labels.iter().any(|v| *v < 0.0) && labels.iter().any(|v| *v > 0.0));
        // Labelled steps are at least the full-strength spacing apart.
        let step = labels[1] - labels[0];
        assert!(step / 880.0 * 70.0 >= Y_LABELS.1 as f64, "{step}");
    }

    #[test]
    fn a_still_signal_gets_the_minimum_span() {
        assert_eq!(span(1e-13, 2e-13, 0.01), (1.5e-13 - 0.01, 1.5e-13 + 0.01));
        assert_eq!(span(-1.0, 3.0, 0.01), (1.0 - 2.2, 1.0 + 2.2));
        assert_eq!(span(f64::NAN, 1.0, 0.5), (-0.5, 0.5));
    }
}
