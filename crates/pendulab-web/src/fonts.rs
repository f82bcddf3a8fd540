//! egui's default fonts, inflated from the copies `build.rs` deflated: the same families,
//! fallbacks and tweaks as `FontDefinitions::default()` with egui's `default_fonts`.

use egui::{FontData, FontDefinitions, FontFamily, FontTweak};
use std::sync::Arc;

fn inflate(packed: &[u8]) -> Vec<u8> {
    miniz_oxide::inflate::decompress_to_vec(packed).expect("build.rs deflated it")
}

/// The fonts the desktop app draws with.
pub fn default_fonts() -> FontDefinitions {
    let mut fonts = FontDefinitions::empty();
    let hack = include_bytes!(concat!(env!("OUT_DIR"), "/Hack-Regular.ttf.deflate"));
    let ubuntu = include_bytes!(concat!(env!("OUT_DIR"), "/Ubuntu-Light.ttf.deflate"));
    let icons = include_bytes!(concat!(env!("OUT_DIR"), "/egui-icons.ttf.deflate"));
    fonts
        .font_data
        .insert("Hack".into(), Arc::new(FontData::from_owned(inflate(hack))));
    fonts.font_data.insert(
        "Ubuntu-Light".into(),
        Arc::new(FontData::from_owned(inflate(ubuntu))),
    );
    fonts.font_data.insert(
        "egui-icons".into(),
        Arc::new(FontData::from_owned(inflate(icons)).tweak(FontTweak {
            scale: 0.90,
            ..Default::default()
        })),
    );
    let family = |names: &[&str]| -> Vec<String> {
        names
            .iter()
            .chain(&["egui-icons"])
            .map(|n| n.to_string())
            .collect()
    };
    fonts
        .families
        .insert(FontFamily::Monospace, family(&["Hack", "Ubuntu-Light"]));
    fonts
        .families
        .insert(FontFamily::Proportional, family(&["Ubuntu-Light"]));
    fonts
}
