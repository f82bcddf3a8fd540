//! Deflate egui's default fonts (Hack, Ubuntu Light, egui's icons) into `OUT_DIR`: the
//! page inflates them at start, so the wasm carries 0.3 MB less and the browser draws
//! with the very fonts the desktop draws with.

fn main() {
    let out = std::path::PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    for (name, bytes) in [
        ("Hack-Regular", epaint_default_fonts::HACK_REGULAR),
        ("Ubuntu-Light", epaint_default_fonts::UBUNTU_LIGHT),
        ("egui-icons", epaint_default_fonts::EGUI_ICONS),
    ] {
        let packed = miniz_oxide::deflate::compress_to_vec(bytes, 10);
        std::fs::write(out.join(format!("{name}.ttf.deflate")), packed)
            .expect("OUT_DIR is writable");
    }
}
