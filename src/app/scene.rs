//! The machine drawn to scale: the core's drawing of the machine (plain shapes in
//! metres) painted with colours for their roles, a ghost of the target attitude, the
//! trail of the machine's tip, and dragging to push.

use egui::{Align2, Color32, FontId, Pos2, Rect, Sense, Shape as EShape, Stroke, Ui, Vec2};
use pendulab_core::control::Target;
use pendulab_core::machine::{DrawInput, Role, Scene, Shape, View};
use pendulab_core::model::State;
use pendulab_core::preset::{ControllerKind, Preset};

/// What the scene needs to draw one frame.
pub struct SceneInput<'a> {
    /// The settings in force (machine, geometry, limits, targets).
    pub preset: &'a Preset,
    /// State (CSV order).
    pub state: State,
    /// Input applied (N or N m).
    pub input: f64,
    /// Tracked reference for `q_a`, if any.
    pub reference: Option<f64>,
    /// Recent positions of the machine's tip (m), oldest first.
    pub trail: &'a [[f64; 2]],
    /// Current external torque (N m).
    pub push: f64,
    /// A line to show in the middle of the scene (how to start), if any.
    pub hint: Option<&'a str>,
    /// A second run's machine to draw as a ghost (its settings and state), if any.
    pub ghost: Option<(&'a Preset, State)>,
    /// The state the controller believes (its estimator's), drawn as a faint ghost.
    pub estimate: Option<State>,
    /// The inspected decision's family: the actuated coordinate of each member now,
    /// drawn as faint ghosts of the actuated part.
    pub family: &'a [f64],
    /// For a projector (presentation): no state line above the machine, larger labels.
    pub large: bool,
}

/// What the user did in the scene.
#[derive(Default)]
pub struct SceneOutput {
    /// Torque the drag asks for (N m), `Some(0.0)` on release.
    pub drag_torque: Option<f64>,
    /// Pixels per metre the machine was drawn at.
    pub scale: f32,
}

/// The core's picture of `preset`'s machine at state `x`.
pub fn picture(preset: &Preset, x: &State, input: f64, reference: Option<f64>, push: f64) -> Scene {
    let limits = preset.limits();
    (preset.machine.draw)(&DrawInput {
        params: preset.plant_params(),
        limits: &limits,
        x,
        u: input,
        reference,
        push,
    })
}

/// The tip a trail follows.
pub fn tip(preset: &Preset, x: &State) -> [f64; 2] {
    picture(preset, x, 0.0, None, 0.0).grab
}

/// Colours of the roles.
struct Palette {
    frame: Color32,
    track: Color32,
    body: Color32,
    link: Color32,
    joint: Color32,
    label: Color32,
}

fn palette(dark: bool, ui: &Ui) -> Palette {
    let v = ui.visuals();
    Palette {
        frame: if dark {
            Color32::from_gray(60)
        } else {
            Color32::from_gray(200)
        },
        track: if dark {
            Color32::from_gray(85)
        } else {
            Color32::from_gray(170)
        },
        body: if dark {
            Color32::from_gray(150)
        } else {
            Color32::from_gray(120)
        },
        link: if dark {
            Color32::from_gray(190)
        } else {
            Color32::from_gray(90)
        },
        joint: v.strong_text_color(),
        label: v.weak_text_color(),
    }
}

const BRASS: Color32 = Color32::from_rgb(196, 160, 60);
const ACCENT: Color32 = Color32::from_rgb(70, 140, 230);
const LIMIT: Color32 = Color32::from_rgb(210, 60, 60);
const INPUT: Color32 = Color32::from_rgb(240, 150, 40);
const INPUT_MAX: Color32 = Color32::from_rgb(230, 50, 50);
const PUSH: Color32 = Color32::from_rgb(240, 228, 66);

fn colour(role: Role, p: &Palette) -> Color32 {
    match role {
        Role::Frame => p.frame,
        Role::Track => p.track,
        Role::Limit => LIMIT,
        Role::Body => p.body,
        Role::Link => p.link,
        Role::Weight => BRASS,
        Role::Joint => p.joint,
        Role::Actuated => ACCENT,
        Role::Input => INPUT,
        Role::InputAtLimit => INPUT_MAX,
        Role::Reference => ACCENT.gamma_multiply(0.7),
        Role::Push => PUSH,
        Role::Label => p.label,
    }
}

/// Metres to pixels: the world point `centre` at the middle of `rect`, `scale` pixels
/// per metre.
#[derive(Clone, Copy)]
struct Fit {
    middle: Pos2,
    scale: f32,
    centre: [f64; 2],
}

impl Fit {
    /// `extent` fitted whole into `rect`.
    fn new(extent: [f64; 4], rect: Rect) -> Self {
        let (w, h) = (extent[2] - extent[0], extent[3] - extent[1]);
        let scale = (rect.width() / w as f32)
            .min(rect.height() / h as f32)
            .max(1e-3);
        Self {
            middle: rect.center(),
            scale,
            centre: [0.5 * (extent[0] + extent[2]), 0.5 * (extent[1] + extent[3])],
        }
    }

    fn at(&self, p: [f64; 2]) -> Pos2 {
        self.middle
            + Vec2::new(
                ((p[0] - self.centre[0]) as f32) * self.scale,
                ((self.centre[1] - p[1]) as f32) * self.scale,
            )
    }

    /// The world point at pixel `pos`.
    fn world(&self, pos: Pos2) -> [f64; 2] {
        let d = pos - self.middle;
        [
            self.centre[0] + (d.x / self.scale) as f64,
            self.centre[1] - (d.y / self.scale) as f64,
        ]
    }

    fn px(&self, m: f64) -> f32 {
        m as f32 * self.scale
    }
}

/// The user's view of the scene: a zoom on the automatic view and a shift of its
/// centre (metres). The automatic view shows the whole machine, or, when that would
/// draw it small (a cart on a long track), fits its height and follows it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Magnification of the automatic view (1: none).
    pub zoom: f64,
    /// Shift of the view's centre (m).
    pub pan: [f64; 2],
}

impl Default for Camera {
    fn default() -> Self {
        Self {
            zoom: 1.0,
            pan: [0.0, 0.0],
        }
    }
}

impl Camera {
    /// Back to the automatic view.
    pub fn fit(&mut self) {
        *self = Self::default();
    }

    /// Is it the automatic view?
    pub fn is_fitted(&self) -> bool {
        *self == Self::default()
    }
}

/// The bounding box `[x0, y0, x1, y1]` of the shapes that move with the machine.
fn moving_extent(view: &View) -> Option<[f64; 4]> {
    let mut b = [
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    let mut grow = |p: [f64; 2], r: f64| {
        b[0] = b[0].min(p[0] - r);
        b[1] = b[1].min(p[1] - r);
        b[2] = b[2].max(p[0] + r);
        b[3] = b[3].max(p[1] + r);
    };
    for s in view.shapes.iter().filter(|s| is_moving_part(s)) {
        match s {
            Shape::Line { a, b, .. } => {
                grow(*a, 0.0);
                grow(*b, 0.0);
            }
            Shape::Circle { c, r, .. } => grow(*c, *r),
            Shape::Polygon { points, .. } => points.iter().for_each(|p| grow(*p, 0.0)),
            _ => {}
        }
    }
    (b[0].is_finite() && b[2] > b[0]).then_some(b)
}

/// The automatic view of `extent` in `area`: the whole of it, or its full height
/// following the machine (centred on `machine`, kept within the extent) when the whole
/// would be drawn at less than 80 % of that scale.
fn auto_fit(extent: [f64; 4], machine: Option<[f64; 4]>, area: Rect) -> Fit {
    let whole = Fit::new(extent, area);
    let (w, h) = (extent[2] - extent[0], extent[3] - extent[1]);
    let tall = area.height() / h as f32;
    let Some(mb) = machine else {
        return whole;
    };
    if whole.scale >= 0.8 * tall || w as f32 * tall <= area.width() {
        return whole;
    }
    let scale = tall;
    let half = (area.width() / scale) as f64 / 2.0;
    let cx = (0.5 * (mb[0] + mb[2])).clamp(extent[0] + half, extent[2] - half);
    Fit {
        middle: area.center(),
        scale,
        centre: [cx, 0.5 * (extent[1] + extent[3])],
    }
}

/// Paint one view's shapes; `tint` replaces every colour (for a ghost).
fn paint(
    painter: &egui::Painter,
    view: &View,
    fit: &Fit,
    pal: &Palette,
    tint: Option<Color32>,
    font: f32,
) {
    for s in &view.shapes {
        let c = |role| tint.unwrap_or_else(|| colour(role, pal));
        match s {
            Shape::Line { a, b, width, role } => {
                painter.line_segment(
                    [fit.at(*a), fit.at(*b)],
                    Stroke::new(fit.px(*width).max(1.5), c(*role)),
                );
            }
            Shape::Circle {
                c: centre,
                r,
                filled,
                role,
            } => {
                let r = fit.px(*r).max(2.0);
                if *filled {
                    painter.circle_filled(fit.at(*centre), r, c(*role));
                } else {
                    painter.circle_stroke(fit.at(*centre), r, Stroke::new(2.0, c(*role)));
                }
            }
            Shape::Polygon { points, role } => {
                let pts: Vec<Pos2> = points.iter().map(|p| fit.at(*p)).collect();
                painter.add(EShape::convex_polygon(
                    pts,
                    c(*role),
                    Stroke::new(1.0, pal.label),
                ));
            }
            Shape::Arrow { from, vector, role } => {
                let a = fit.at(*from);
                let b = fit.at([from[0] + vector[0], from[1] + vector[1]]);
                // At least 12 px, so a small input still shows its direction.
                let d = b - a;
                let d = if d.length() < 12.0 {
                    d.normalized() * 12.0
                } else {
                    d
                };
                if d.is_finite() {
                    painter.arrow(a, d, Stroke::new(3.0, c(*role)));
                }
            }
            Shape::Arc {
                c: centre,
                r,
                start,
                sweep,
                role,
            } => {
                let n = 32;
                let pts: Vec<Pos2> = (0..=n)
                    .map(|k| {
                        let a = start + sweep * k as f64 / n as f64;
                        fit.at([centre[0] + r * a.cos(), centre[1] + r * a.sin()])
                    })
                    .collect();
                let stroke = Stroke::new(3.0, c(*role));
                painter.add(EShape::line(pts.clone(), stroke));
                if let [.., p, q] = pts[..] {
                    let dir = (q - p).normalized() * 10.0;
                    if dir.is_finite() {
                        painter.arrow(q - dir, dir, stroke);
                    }
                }
            }
            Shape::Text { at, text, role } => {
                // Kept whole inside the scene: a label that would run past its right
                // edge (large type on a projector) moves left.
                let galley =
                    painter.layout_no_wrap(text.to_string(), FontId::proportional(font), c(*role));
                let p = fit.at(*at);
                let right = painter.clip_rect().right() - 4.0;
                let x =
                    p.x.min(right - galley.size().x)
                        .max(painter.clip_rect().left());
                painter.galley(egui::pos2(x, p.y - galley.size().y / 2.0), galley, c(*role));
            }
        }
    }
}

/// Is this shape one of the machine's links (what a ghost of an attitude shows)?
fn is_link(s: &Shape) -> bool {
    matches!(
        s,
        Shape::Line {
            role: Role::Link | Role::Actuated,
            ..
        } | Shape::Circle {
            role: Role::Weight,
            ..
        }
    )
}

/// The role of a shape.
fn role_of(s: &Shape) -> Role {
    match s {
        Shape::Line { role, .. }
        | Shape::Circle { role, .. }
        | Shape::Polygon { role, .. }
        | Shape::Arrow { role, .. }
        | Shape::Arc { role, .. }
        | Shape::Text { role, .. } => *role,
    }
}

/// Is this shape part of the moving machine (what a comparison's ghost shows)?
fn is_moving_part(s: &Shape) -> bool {
    let role = role_of(s);
    matches!(
        role,
        Role::Body | Role::Link | Role::Weight | Role::Joint | Role::Actuated
    ) && !matches!(
        s,
        Shape::Text { .. } | Shape::Arrow { .. } | Shape::Arc { .. }
    )
}

/// Draw the machine and handle dragging it (to push it), scrolling (zoom about the
/// pointer), Shift-dragging or dragging with the middle or right button (pan), and
/// double-clicking (back to the automatic view).
pub fn show(ui: &mut Ui, input: &SceneInput<'_>, camera: &mut Camera) -> SceneOutput {
    let (rect, response) = ui.allocate_exact_size(ui.available_size(), Sense::click_and_drag());
    let painter = ui.painter_at(rect);
    let dark = ui.visuals().dark_mode;
    let pal = palette(dark, ui);
    let preset = input.preset;
    let m = preset.machine;
    let scene = picture(
        preset,
        &input.state,
        input.input,
        input.reference,
        input.push,
    );
    let top = if input.large {
        4.0
    } else {
        36.0_f32.min(0.25 * rect.height())
    };
    // Labels a room can read from its back row (presentation), else the window's size.
    let font = if input.large { 13.0 } else { 11.0 };
    let margin = if input.large { 4.0 } else { 10.0 };
    let area = Rect::from_min_max(
        rect.min + Vec2::new(margin, top),
        rect.max - Vec2::new(margin, margin),
    );
    let main = &scene.views[0];
    if response.double_clicked() {
        camera.fit();
    }
    // What the run will show: the drawing's extent, and the machine as it starts (a
    // swing-up's pole hanging below the track) and as it is.
    let start = picture(preset, &preset.initial, 0.0, None, 0.0);
    let mut extent = main.extent;
    for b in [moving_extent(&start.views[0]), moving_extent(main)]
        .into_iter()
        .flatten()
    {
        extent = [
            extent[0].min(b[0]),
            extent[1].min(b[1] - 0.02 * (b[3] - b[1])),
            extent[2].max(b[2]),
            extent[3].max(b[3]),
        ];
    }
    let auto = auto_fit(extent, moving_extent(main), area);
    let following = auto.scale > Fit::new(extent, area).scale * 1.001;
    let mut fit = Fit {
        scale: auto.scale * camera.zoom as f32,
        centre: [
            auto.centre[0] + camera.pan[0],
            auto.centre[1] + camera.pan[1],
        ],
        ..auto
    };
    if let Some(pos) = response.hover_pos() {
        let (scroll, pinch) = ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta()));
        let factor = (scroll as f64 * 0.003).exp() * pinch as f64;
        if factor != 1.0 && factor.is_finite() {
            // The point under the pointer stays under it.
            let w = fit.world(pos);
            camera.zoom = (camera.zoom * factor).clamp(0.1, 50.0);
            fit.scale = auto.scale * camera.zoom as f32;
            let d = pos - fit.middle;
            fit.centre = [
                w[0] - (d.x / fit.scale) as f64,
                w[1] + (d.y / fit.scale) as f64,
            ];
            camera.pan = [
                fit.centre[0] - auto.centre[0],
                fit.centre[1] - auto.centre[1],
            ];
        }
    }
    let panning = ui.input(|i| {
        i.modifiers.shift
            || i.pointer.button_down(egui::PointerButton::Secondary)
            || i.pointer.button_down(egui::PointerButton::Middle)
    });
    if response.dragged() && panning {
        let d = response.drag_delta();
        camera.pan[0] -= (d.x / fit.scale) as f64;
        camera.pan[1] += (d.y / fit.scale) as f64;
        fit.centre = [
            auto.centre[0] + camera.pan[0],
            auto.centre[1] + camera.pan[1],
        ];
    }

    // Ghost of the target attitude.
    if preset.controller.kind != ControllerKind::None {
        if let Some(t) = preset.targets().first() {
            let ghost = picture(preset, &target_state(t), 0.0, None, 0.0);
            let mut v = ghost.views[0].clone();
            v.shapes.retain(is_link);
            paint(
                &painter,
                &v,
                &fit,
                &pal,
                Some(Color32::from_rgba_unmultiplied(120, 200, 120, 70)),
                11.0,
            );
        }
    }
    // Trail of the tip, fading with age: a few paths of one shade each (a segment of
    // its own shade per point would be hundreds of shapes).
    const SHADES: usize = 8;
    let n = input.trail.len();
    if n >= 2 {
        let per = n.div_ceil(SHADES);
        for k in 0..SHADES {
            let (a, b) = (k * per, ((k + 1) * per + 1).min(n));
            if b <= a + 1 {
                continue;
            }
            let alpha = (((k + 1) as f32 / SHADES as f32) * 160.0) as u8;
            let pts: Vec<Pos2> = input.trail[a..b].iter().map(|p| fit.at(*p)).collect();
            painter.add(EShape::line(
                pts,
                Stroke::new(
                    1.5,
                    Color32::from_rgba_unmultiplied(ACCENT.r(), ACCENT.g(), ACCENT.b(), alpha),
                ),
            ));
        }
    }
    // The family's members, the actuated part alone, faint.
    for q in input.family {
        let mut x = input.state;
        x[0] = *q;
        if x.iter().all(|v| v.is_finite()) {
            let g = picture(preset, &x, 0.0, None, 0.0);
            let mut v = g.views[0].clone();
            v.shapes.retain(|s| role_of(s) == Role::Actuated);
            paint(
                &painter,
                &v,
                &fit,
                &pal,
                Some(Color32::from_rgba_unmultiplied(86, 180, 233, 60)),
                11.0,
            );
        }
    }
    // The comparison's machine, translucent, under the first run's.
    if let Some((gp, gx)) = input.ghost {
        if gx.iter().all(|v| v.is_finite()) {
            let g = picture(gp, &gx, 0.0, None, 0.0);
            let mut v = g.views[0].clone();
            v.shapes.retain(is_moving_part);
            let c = crate::palette::RUN_COLOURS[1];
            paint(
                &painter,
                &v,
                &fit,
                &pal,
                Some(Color32::from_rgba_unmultiplied(c.r(), c.g(), c.b(), 120)),
                11.0,
            );
        }
    }
    // Where the controller thinks the machine is: a faint outline under it.
    if let Some(xe) = input.estimate.filter(|x| x.iter().all(|v| v.is_finite())) {
        let g = picture(preset, &xe, 0.0, None, 0.0);
        let mut v = g.views[0].clone();
        v.shapes.retain(is_moving_part);
        let c = pal.label;
        paint(
            &painter,
            &v,
            &fit,
            &pal,
            Some(Color32::from_rgba_unmultiplied(c.r(), c.g(), c.b(), 70)),
            11.0,
        );
    }
    paint(&painter, main, &fit, &pal, None, font);
    if following {
        track_ruler(&painter, &fit, area, preset, &pal, font);
    }

    // Insets (views from another angle, gauges) in the top-right corner.
    let mut y = rect.top() + top;
    for view in &scene.views[1..] {
        let w = (rect.width() * 0.24).clamp(120.0, 260.0);
        let h = w * ((view.extent[3] - view.extent[1]) / (view.extent[2] - view.extent[0])) as f32;
        let r = Rect::from_min_size(
            Pos2::new(rect.right() - w - 10.0, y),
            Vec2::new(w, h + 18.0),
        );
        painter.rect_filled(r, 4.0, ui.visuals().extreme_bg_color.gamma_multiply(0.9));
        painter.text(
            r.left_top() + Vec2::new(6.0, 3.0),
            Align2::LEFT_TOP,
            view.title,
            FontId::proportional(11.0),
            pal.label,
        );
        let inner = Rect::from_min_max(r.min + Vec2::new(6.0, 18.0), r.max - Vec2::new(6.0, 4.0));
        paint(
            &painter,
            view,
            &Fit::new(view.extent, inner),
            &pal,
            None,
            10.0,
        );
        y += h + 28.0;
    }

    // The state and limits, for readers new to the machine (not on a projector: the
    // caption above has the time and status).
    let coords: Vec<String> = m
        .coordinates
        .iter()
        .enumerate()
        .map(|(i, c)| format!("{} = {:+.4} {}", c.name, input.state[2 * i], c.unit()))
        .collect();
    let limits = preset.limits();
    let limit = limits
        .actuated
        .map_or(String::new(), |b| format!("{} +-{}   ", b.name, b.value));
    if !input.large {
        painter.text(
            rect.left_top() + Vec2::new(8.0, 6.0),
            Align2::LEFT_TOP,
            format!(
                "{}   {} = {:+.3} {}\n{limit}drag: push   Shift+drag: pan   scroll: zoom",
                coords.join("   "),
                m.input.symbol,
                input.input,
                m.input.unit
            ),
            FontId::proportional(12.0),
            pal.label,
        );
    }
    if input.push.abs() > 1e-9 {
        painter.text(
            fit.at(scene.grab) + Vec2::new(0.0, -18.0),
            Align2::CENTER_BOTTOM,
            format!("push {:+.3} N m", input.push),
            FontId::proportional(12.0),
            PUSH,
        );
    }
    if let Some(hint) = input.hint.filter(|_| rect.height() >= 240.0) {
        // Wrapped to the scene's width: a narrow scene shows all of it on two lines.
        let colour = ui.visuals().strong_text_color();
        let galley = painter.layout(
            hint.to_string(),
            FontId::proportional(14.0),
            colour,
            (rect.width() - 20.0).max(40.0),
        );
        let pos = egui::pos2(
            rect.center().x - galley.size().x / 2.0,
            rect.bottom() - 10.0 - galley.size().y,
        );
        painter.galley(pos, galley, colour);
    }

    if !camera.is_fitted() {
        painter.text(
            rect.right_bottom() + Vec2::new(-8.0, -6.0),
            Align2::RIGHT_BOTTOM,
            format!("zoom {:.2}x: double-click or F fits", camera.zoom),
            FontId::proportional(11.0),
            pal.label,
        );
    }
    let mut out = SceneOutput {
        scale: fit.scale,
        ..Default::default()
    };
    if response.dragged() && !panning {
        if let Some(pos) = response.interact_pointer_pos() {
            let grab = fit.at(scene.grab);
            let width = main.extent[2] - main.extent[0];
            let dx = ((pos.x - grab.x) / fit.scale) as f64;
            let scale = m.push_scale;
            out.drag_torque = Some((scale * dx / (0.25 * width)).clamp(-2.0 * scale, 2.0 * scale));
        }
    } else if response.drag_stopped() || (panning && response.drag_started()) {
        out.drag_torque = Some(0.0);
    }
    out
}

/// Where the view follows a cart along a long track: a ruler on the track (ticks and
/// metres) and, for a stop out of view, its position at the scene's edge.
fn track_ruler(
    painter: &egui::Painter,
    fit: &Fit,
    area: Rect,
    preset: &Preset,
    pal: &Palette,
    font: f32,
) {
    // A track: the actuated coordinate a position in metres, its limit a stop (not a
    // speed limit, as a reaction wheel's).
    let Some(stop) = preset
        .limits()
        .actuated
        .filter(|s| preset.machine.actuated().unit() == "m" && !s.name.contains("speed"))
    else {
        return;
    };
    let (left, right) = (
        fit.world(area.left_top())[0],
        fit.world(area.right_top())[0],
    );
    let step = crate::plot_axes::nice_step((right - left) / 8.0);
    let y = fit.at([0.0, 0.0]).y;
    let mut k = (left / step).ceil() as i64;
    while (k as f64) * step <= right && k - ((left / step).ceil() as i64) < 64 {
        let x = k as f64 * step;
        let px = fit.at([x, 0.0]).x;
        painter.line_segment(
            [egui::pos2(px, y + 2.0), egui::pos2(px, y + 9.0)],
            Stroke::new(1.0, pal.label),
        );
        painter.text(
            egui::pos2(px, y + 10.0),
            Align2::CENTER_TOP,
            pendulab_core::fmt::short((x * 1e6).round() / 1e6),
            FontId::proportional(font - 1.0),
            pal.label,
        );
        k += 1;
    }
    for (at, side) in [(-stop.value, -1.0), (stop.value, 1.0)] {
        let out = if side < 0.0 { at < left } else { at > right };
        if out {
            let (x, align, arrow) = if side < 0.0 {
                (area.left() + 2.0, Align2::LEFT_BOTTOM, "<-")
            } else {
                (area.right() - 2.0, Align2::RIGHT_BOTTOM, "->")
            };
            let text = if side < 0.0 {
                format!("{arrow} {} {:+} m", stop.name, at)
            } else {
                format!("{} {:+} m {arrow}", stop.name, at)
            };
            painter.text(
                egui::pos2(x, y - 4.0),
                align,
                text,
                FontId::proportional(font),
                LIMIT,
            );
        }
    }
}

/// The state of a target (its `xi_f` and `eta_f`).
fn target_state(t: &Target) -> State {
    let mut x = State::zeros();
    x[0] = t.xi_f[0];
    x[1] = t.xi_f[1];
    for i in 0..t.n_eta {
        x[2 + i] = t.eta_f[i];
    }
    x
}
