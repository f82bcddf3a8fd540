//! Colours every view reads the same way: the app's plots, scene and panels, and the
//! pictures of `compare` and the studies.

use egui::Color32;

/// One colour per run where runs are overlaid (a comparison): the first run's, then
/// the others' (Okabe-Ito: sky blue, reddish purple, bluish green, orange, vermillion).
pub const RUN_COLOURS: [Color32; 5] = [
    Color32::from_rgb(86, 180, 233),
    Color32::from_rgb(204, 121, 167),
    Color32::from_rgb(0, 158, 115),
    Color32::from_rgb(230, 159, 0),
    Color32::from_rgb(213, 94, 0),
];

/// Text that asks for attention without being an error: settings that are not the
/// preset their title names, a step not done yet.
pub const WARNING: Color32 = Color32::from_rgb(230, 160, 60);
