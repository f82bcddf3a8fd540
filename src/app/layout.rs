//! Where things go in the window, as plain geometry (no egui state), so that every
//! size from 640x400 up is a tested case rather than a hope.
//!
//! - Side panels (parameters on the left, section and solver on the right) are shown
//!   beside the centre when the window is at least [`WIDE`] points wide; narrower, they
//!   collapse to a tab strip and open on demand (`[` and `]`).
//! - The centre holds the scene, the time scrubber and the time plots: side by side
//!   (scene left) when the centre is much wider than high, as on a projector, else
//!   stacked. The scene gets at least [`SCENE_SHARE`] of the window's area where the
//!   centre allows it, and as many time plots are shown as fit at
//!   [`super::plots::MIN_PLOT_HEIGHT`] each.

use egui::{Rect, Vec2};

/// Narrowest window (points) with both side panels open beside the centre.
pub const WIDE: f32 = 1360.0;
/// Below this width (a phone held upright) the side panels open as windows over the
/// centre, which keeps the whole width, and the top bar folds into one menu.
pub const NARROW: f32 = 600.0;
/// Share of the window's area the scene aims for.
pub const SCENE_SHARE: f32 = 0.46;
/// Height of one line of the scrubber (points).
pub const SCRUB_LINE: f32 = 26.0;
/// Narrowest scrubber that keeps its buttons on the slider's line.
pub const SCRUB_ONE_LINE: f32 = 800.0;
/// Gap between the scene and the plots.
const GAP: f32 = 6.0;

/// The centre's parts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Body {
    /// Scene left and plots right (else stacked).
    pub side_by_side: bool,
    /// The scene.
    pub scene: Rect,
    /// The scrubber (one or two lines).
    pub scrubber: Rect,
    /// The time plots.
    pub plots: Rect,
    /// How many time plots fit.
    pub n_plots: usize,
    /// Drawn for a projector (presentation mode): large labels, no state line.
    pub large: bool,
}

/// Lines the scrubber needs at `width`.
pub fn scrub_lines(width: f32) -> usize {
    if width >= SCRUB_ONE_LINE {
        1
    } else {
        2
    }
}

/// The centre's parts in `area`, for a window of `window` points; `max_plots` bounds
/// the time plots (two in presentation mode).
pub fn body(area: Rect, window: Vec2, max_plots: usize) -> Body {
    let (w, h) = (area.width().max(1.0), area.height().max(1.0));
    let side_by_side = w >= 1.45 * h && w >= 560.0;
    let plot_min = super::plots::MIN_PLOT_HEIGHT;
    let fit = |height: f32| ((height / plot_min).floor() as usize).clamp(1, max_plots.max(1));
    if side_by_side {
        let wanted = SCENE_SHARE * window.x * window.y;
        let scene_w = (wanted / h).clamp(0.5 * w, 0.62 * w);
        let scrub_h = SCRUB_LINE * scrub_lines(scene_w) as f32;
        let scene = Rect::from_min_size(area.min, Vec2::new(scene_w, (h - scrub_h).max(40.0)));
        let scrubber = Rect::from_min_size(scene.left_bottom(), Vec2::new(scene_w, scrub_h));
        let plots = Rect::from_min_max(egui::pos2(scene.right() + GAP, area.top()), area.max);
        Body {
            side_by_side,
            scene,
            scrubber,
            plots,
            n_plots: fit(plots.height()),
            large: false,
        }
    } else {
        let scrub_h = SCRUB_LINE * scrub_lines(w) as f32;
        // The scene's share, but room for at least one plot.
        let most = (h - scrub_h - plot_min).max(0.35 * h);
        let scene_h = (0.42 * h).min(most).max(60.0);
        let scene = Rect::from_min_size(area.min, Vec2::new(w, scene_h));
        let scrubber = Rect::from_min_size(scene.left_bottom(), Vec2::new(w, scrub_h));
        let plots = Rect::from_min_max(egui::pos2(area.left(), scrubber.bottom() + GAP), area.max);
        Body {
            side_by_side,
            scene,
            scrubber,
            plots,
            n_plots: fit(plots.height()),
            large: false,
        }
    }
}

/// Presentation's share of the width for the scene, where the window is wide.
pub const PRESENT_SCENE_SHARE: f32 = 0.74;
/// Narrowest column of plots in presentation (points).
pub const PRESENT_PLOTS_MIN: f32 = 200.0;

/// How many time plots (at most `max`) fit in `height` points.
pub fn plots_fitting(height: f32, max: usize) -> usize {
    ((height / super::plots::MIN_PLOT_HEIGHT).floor() as usize).clamp(1, max.max(1))
}

/// Presentation mode's parts in `area`: the scene as large as the room allows beside a
/// column of up to three plots (the unactuated, the actuated and the input: every
/// preset's key plot among them), or above them on a window taller than wide.
pub fn presentation(area: Rect, max_plots: usize) -> Body {
    let (w, h) = (area.width().max(1.0), area.height().max(1.0));
    let fit = |height: f32| plots_fitting(height, max_plots);
    let side_by_side = w >= 1.1 * h;
    let (scene, plots) = if side_by_side {
        let plots_w = (w * (1.0 - PRESENT_SCENE_SHARE))
            .max(PRESENT_PLOTS_MIN)
            .min(0.45 * w);
        let scene = Rect::from_min_size(area.min, Vec2::new(w - plots_w - GAP, h));
        let plots = Rect::from_min_max(egui::pos2(scene.right() + GAP, area.top()), area.max);
        (scene, plots)
    } else {
        let scene = Rect::from_min_size(area.min, Vec2::new(w, 0.6 * h));
        let plots = Rect::from_min_max(egui::pos2(area.left(), scene.bottom() + GAP), area.max);
        (scene, plots)
    };
    Body {
        side_by_side,
        scene,
        scrubber: Rect::from_min_size(scene.left_bottom(), Vec2::ZERO),
        plots,
        n_plots: fit(plots.height()),
        large: true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(w: f32, h: f32) -> Rect {
        Rect::from_min_size(egui::pos2(0.0, 100.0), Vec2::new(w, h))
    }

    #[test]
    fn a_projector_gets_the_scene_beside_the_plots_and_its_share_of_the_window() {
        for (w, h) in [(1024.0, 768.0), (1280.0, 720.0)] {
            // The centre under the top bars, side panels collapsed.
            let b = body(area(w - 16.0, h - 110.0), Vec2::new(w, h), 4);
            assert!(b.side_by_side, "{w}x{h}");
            let share = b.scene.area() / (w * h);
            assert!(share >= 0.40, "{w}x{h}: scene {share}");
            assert!(b.n_plots >= 3, "{w}x{h}: {} plots", b.n_plots);
            assert!(b.plots.left() >= b.scene.right());
        }
    }

    #[test]
    fn every_part_stays_inside_the_centre_at_every_size() {
        for (w, h) in [
            (640.0, 400.0),
            (800.0, 600.0),
            (1024.0, 768.0),
            (1280.0, 720.0),
            (1400.0, 900.0),
            (700.0, 1000.0),
        ] {
            let a = area(w, h - 120.0);
            let b = body(a, Vec2::new(w, h), 4);
            for r in [b.scene, b.scrubber, b.plots] {
                assert!(
                    a.expand(0.5).contains_rect(r),
                    "{w}x{h}: {r:?} outside {a:?}"
                );
                assert!(r.width() > 0.0 && r.height() > 0.0, "{w}x{h}: {r:?}");
            }
            assert!(!b.scene.intersects(b.plots.shrink(1.0)), "{w}x{h}");
            assert!(b.n_plots >= 1);
            assert!(
                b.plots.height() >= b.n_plots as f32 * super::super::plots::MIN_PLOT_HEIGHT * 0.99
                    || b.n_plots == 1
            );
        }
    }

    #[test]
    fn presentation_shows_at_most_two_plots() {
        let b = body(area(1900.0, 1000.0), Vec2::new(1920.0, 1080.0), 2);
        assert_eq!(b.n_plots, 2);
    }
}
