//! The machine drawn to scale from its parameters.

use egui::{Align2, Color32, FontId, Pos2, Rect, Sense, Shape, Stroke, Ui, Vec2};
use pendulab_core::preset::Preset;

/// What the scene needs to draw one frame.
pub struct SceneInput<'a> {
    /// The settings in force (geometry, limits, targets).
    pub preset: &'a Preset,
    /// State `(s, s', theta, theta')`.
    pub state: [f64; 4],
    /// Force applied (N).
    pub force: f64,
    /// Tracked reference `s_ref`, if any.
    pub s_ref: Option<f64>,
    /// Recent positions of the slide centre `(x, y)` in metres, oldest first.
    pub trail: &'a [[f64; 2]],
    /// Current external torque (N m).
    pub torque: f64,
}

/// What the user did in the scene.
#[derive(Default)]
pub struct SceneOutput {
    /// Torque the drag asks for (N m), `Some(0.0)` on release.
    pub drag_torque: Option<f64>,
}

/// Drag gain: N m of torque per metre of pointer offset from the rod's top.
const DRAG_GAIN: f64 = 2.0;
/// Largest drag torque (N m).
const DRAG_MAX: f64 = 1.0;
/// Drawn length of the sliding rod (m): the real rod is longer than its travel.
const ROD_LENGTH: f64 = 0.24;

/// Position of the slide centre in metres (pivot at the origin, y up).
pub fn slide_centre(l0: f64, s: f64, theta: f64) -> [f64; 2] {
    let (sn, cs) = theta.sin_cos();
    [l0 * sn + s * cs, l0 * cs - s * sn]
}

/// Draw the ECP 505 and handle dragging the pendulum.
pub fn show(ui: &mut Ui, input: &SceneInput<'_>) -> SceneOutput {
    let (rect, response) = ui.allocate_exact_size(ui.available_size(), Sense::drag());
    let painter = ui.painter_at(rect);
    let visuals = ui.visuals();
    let dark = visuals.dark_mode;
    let fg = visuals.strong_text_color();
    let faint = visuals.weak_text_color();
    let brass = Color32::from_rgb(196, 160, 60);
    let steel = if dark {
        Color32::from_gray(190)
    } else {
        Color32::from_gray(90)
    };
    let accent = Color32::from_rgb(70, 140, 230);

    let p = &input.preset.plant;
    let [s, _, theta, _] = input.state;
    // Scale: the machine (rod, slide travel, counterweights) fills the height.
    let extent_up = p.l0 + 0.08;
    let extent_down = (-p.lc).max(0.0) + 0.12;
    let scale = ((rect.height() as f64 - 40.0) / (extent_up + extent_down))
        .min((rect.width() as f64 - 40.0) / (2.0 * (p.slide_limit + ROD_LENGTH).max(p.l0)))
        .max(1.0);
    let pivot = Pos2::new(
        rect.center().x,
        rect.top() + 20.0 + (extent_up * scale) as f32,
    );
    let to_screen = |x: f64, y: f64| pivot + Vec2::new((x * scale) as f32, (-y * scale) as f32);
    let px = |m: f64| (m * scale) as f32;

    // Base and pivot.
    let base_top = to_screen(0.0, -0.02);
    let base = vec![
        base_top + Vec2::new(-px(0.03), 0.0),
        base_top + Vec2::new(px(0.03), 0.0),
        base_top + Vec2::new(px(0.09), px(0.10)),
        base_top + Vec2::new(-px(0.09), px(0.10)),
    ];
    painter.add(Shape::convex_polygon(
        base,
        if dark {
            Color32::from_gray(60)
        } else {
            Color32::from_gray(200)
        },
        Stroke::new(1.0, faint),
    ));

    // Ghost of the target attitude.
    if let Some(target) = input.preset.controller.targets.first() {
        if input.preset.controller.kind == pendulab_core::preset::ControllerKind::Nmpc {
            let th = target.eta_f[0];
            let top = slide_centre(p.l0, 0.0, th);
            let ghost = Color32::from_rgba_unmultiplied(120, 200, 120, 90);
            painter.line_segment([pivot, to_screen(top[0], top[1])], Stroke::new(2.0, ghost));
            let c = slide_centre(p.l0, target.xi_f[0], th);
            painter.circle_stroke(to_screen(c[0], c[1]), 6.0, Stroke::new(1.5, ghost));
        }
    }

    // Pendulum rod from the counterweights to the bearing.
    let (sn, cs) = theta.sin_cos();
    let along = |d: f64| to_screen(d * sn, d * cs);
    let bottom = p.lc.min(-0.04);
    painter.line_segment(
        [along(bottom), along(p.l0)],
        Stroke::new(px(0.012).max(3.0), steel),
    );
    // Counterweights at lc (the rod's centre of mass).
    let cw = along(p.lc);
    let cw_half = Vec2::new(px(0.03), px(0.015));
    let cw_rect = Rect::from_center_size(cw, cw_half * 2.0);
    painter.add(Shape::convex_polygon(
        rotated_rect(cw_rect, theta as f32),
        brass,
        Stroke::new(1.0, fg),
    ));
    painter.circle(pivot, px(0.012).max(4.0), fg, Stroke::NONE);

    // Linear bearing at the top, with the travel limits.
    let perp = |d: f64| {
        let c = slide_centre(p.l0, d, theta);
        to_screen(c[0], c[1])
    };
    painter.line_segment(
        [perp(-p.slide_limit), perp(p.slide_limit)],
        Stroke::new(
            px(0.02).max(4.0),
            if dark {
                Color32::from_gray(80)
            } else {
                Color32::from_gray(170)
            },
        ),
    );
    let normal = Vec2::new(sn as f32, -cs as f32) * px(0.025);
    for lim in [-p.slide_limit, p.slide_limit] {
        let c = perp(lim);
        painter.line_segment(
            [c - normal, c + normal],
            Stroke::new(2.5, Color32::from_rgb(210, 60, 60)),
        );
    }
    // Ghost of the reference s_ref.
    if let Some(r) = input.s_ref {
        let c = perp(r.clamp(-p.slide_limit * 1.5, p.slide_limit * 1.5));
        painter.circle_stroke(
            c,
            px(0.018).max(5.0),
            Stroke::new(1.5, accent.gamma_multiply(0.8)),
        );
    }

    // The sliding rod with its brass end weights.
    let (a, b) = (perp(s - ROD_LENGTH / 2.0), perp(s + ROD_LENGTH / 2.0));
    painter.line_segment([a, b], Stroke::new(px(0.008).max(2.5), fg));
    for end in [a, b] {
        painter.circle(end, px(0.022).max(5.0), brass, Stroke::new(1.0, fg));
    }
    let centre = perp(s);
    painter.circle(centre, px(0.01).max(3.0), fg, Stroke::NONE);

    // Trail of the rod's top, fading with age (drawn over the bearing).
    let n = input.trail.len();
    for (i, w) in input.trail.windows(2).enumerate() {
        let alpha = ((i as f32 / n as f32) * 160.0) as u8;
        painter.line_segment(
            [to_screen(w[0][0], w[0][1]), to_screen(w[1][0], w[1][1])],
            Stroke::new(
                1.5,
                Color32::from_rgba_unmultiplied(accent.r(), accent.g(), accent.b(), alpha),
            ),
        );
    }

    // The force on the slide, to scale with the force limit; red at the limit.
    let frac = (input.force / p.force_limit).clamp(-1.0, 1.0);
    if frac.abs() > 1e-3 {
        let dir = Vec2::new(cs as f32, sn as f32); // along +s on screen (y flipped)
                                                   // At least 12 px long so small forces still show their direction.
        let len = (px(0.2) * frac.abs() as f32).max(12.0) * frac.signum() as f32;
        let at_limit = input.force.abs() >= 0.98 * p.force_limit;
        let color = if at_limit {
            Color32::from_rgb(230, 50, 50)
        } else {
            Color32::from_rgb(240, 150, 40)
        };
        // Drawn beside the rod, on the pivot side, so it does not hide the slide.
        let start = centre - normal * 2.2;
        painter.arrow(start, dir * len, Stroke::new(3.0, color));
        painter.text(
            start - normal * 0.8,
            Align2::CENTER_TOP,
            format!("F = {:+.2} N", input.force),
            FontId::proportional(12.0),
            color,
        );
    }
    if input.torque.abs() > 1e-9 {
        painter.text(
            pivot + Vec2::new(0.0, 30.0),
            Align2::CENTER_TOP,
            format!("push {:+.2} N m", input.torque),
            FontId::proportional(12.0),
            Color32::from_rgb(230, 80, 160),
        );
    }

    // Names of the parts, for readers new to the machine.
    let label_font = FontId::proportional(11.0);
    painter.text(
        pivot + Vec2::new(px(0.03) + 6.0, 0.0),
        Align2::LEFT_CENTER,
        "pivot",
        label_font.clone(),
        faint,
    );
    painter.text(
        along(p.l0 * 0.55) + Vec2::new(10.0, 0.0),
        Align2::LEFT_CENTER,
        "pendulum, theta (unactuated)",
        label_font.clone(),
        faint,
    );
    painter.text(
        perp(p.slide_limit) + Vec2::new(10.0, -14.0),
        Align2::LEFT_BOTTOM,
        "sliding rod, s (actuated by F)",
        label_font.clone(),
        faint,
    );
    painter.text(
        cw + Vec2::new(px(0.03) + 8.0, 8.0),
        Align2::LEFT_TOP,
        "counterweights at lc",
        label_font,
        faint,
    );

    // Labels.
    painter.text(
        rect.left_top() + Vec2::new(8.0, 6.0),
        Align2::LEFT_TOP,
        format!(
            "theta = {:+.4} rad   s = {:+.4} m\nslide travel +-{} m (red marks)   drag the pendulum to push it",
            theta, s, p.slide_limit
        ),
        FontId::proportional(12.0),
        faint,
    );

    let mut out = SceneOutput::default();
    if response.dragged() {
        if let Some(pos) = response.interact_pointer_pos() {
            let top = perp(0.0);
            let dx = ((pos.x - top.x) as f64) / scale;
            out.drag_torque = Some((DRAG_GAIN * dx).clamp(-DRAG_MAX, DRAG_MAX));
        }
    } else if response.drag_stopped() {
        out.drag_torque = Some(0.0);
    }
    out
}

fn rotated_rect(r: Rect, angle: f32) -> Vec<Pos2> {
    let c = r.center();
    let (s, co) = angle.sin_cos();
    [
        r.left_top(),
        r.right_top(),
        r.right_bottom(),
        r.left_bottom(),
    ]
    .into_iter()
    .map(|p| {
        let d = p - c;
        c + Vec2::new(d.x * co - d.y * s, d.x * s + d.y * co)
    })
    .collect()
}
