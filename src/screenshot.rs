//! Headless rendering of the whole app window into a PNG: offscreen wgpu through
//! egui_kittest's renderer, no window and no display needed (Mesa's software
//! rasterisers lavapipe or llvmpipe do on a machine without a GPU).

use crate::app::PendulabApp;
use crate::cli::{load_preset, BadInput, ScreenshotArgs};
use anyhow::{Context, Result};

/// Parse `WIDTHxHEIGHT`.
pub fn parse_size(text: &str) -> Result<(u32, u32)> {
    let bad = || {
        BadInput(format!("--size {text:?}: expected WIDTHxHEIGHT in pixels, each between 200 and 8192, e.g. 1280x800"))
    };
    let (w, h) = text.trim().split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    if !(200..=8192).contains(&w) || !(200..=8192).contains(&h) {
        return Err(bad().into());
    }
    Ok((w, h))
}

/// Fail loudly, naming the package to install, when wgpu finds no adapter at all.
pub fn ensure_adapter() -> Result<()> {
    let instance = wgpu::Instance::default();
    let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
    if adapters.is_empty() {
        anyhow::bail!(
            "no graphics adapter found, not even a software one: install Mesa's software \
             renderer (Debian: `apt-get install mesa-vulkan-drivers` for lavapipe, or \
             `libgl1-mesa-dri libegl1` for llvmpipe)"
        );
    }
    Ok(())
}

/// Render `app` in a window of `width` x `height` logical pixels (at 1 pixel per point).
pub fn render(app: PendulabApp, width: u32, height: u32) -> Result<image::RgbaImage> {
    ensure_adapter()?;
    let mut harness = egui_kittest::Harness::builder()
        .with_size(egui::vec2(width as f32, height as f32))
        .with_pixels_per_point(1.0)
        .wgpu()
        .build_eframe(|_cc| app);
    // A few passes let panels and plots settle their layout.
    harness.run_steps(4);
    harness
        .render()
        .map_err(|e| anyhow::anyhow!("rendering failed: {e}"))
}

/// `pendulab screenshot`.
pub fn run(args: ScreenshotArgs) -> Result<()> {
    let time: f64 = args
        .time
        .trim()
        .parse()
        .map_err(|_| BadInput(format!("--time {:?}: not a number", args.time)))?;
    if !time.is_finite() || !(0.0..=1e5).contains(&time) {
        return Err(BadInput(format!(
            "--time {}: must be between 0 and 100000 s",
            args.time
        ))
        .into());
    }
    let (w, h) = parse_size(&args.size)?;
    if args
        .out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
        != Some("png")
    {
        return Err(BadInput(format!(
            "--out {}: the file must end in .png",
            args.out.display()
        ))
        .into());
    }
    let parent = args
        .out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    if !parent.is_dir() {
        return Err(BadInput(format!(
            "--out {}: the folder {} does not exist",
            args.out.display(),
            parent.display()
        ))
        .into());
    }
    let preset = load_preset(&args.preset, &[])?;
    let mut app = PendulabApp::headless(preset, &args.preset.preset);
    app.advance(time);
    let image = render(app, w, h)?;
    let mut png = Vec::new();
    image
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .context("encoding the PNG")?;
    crate::output::write_atomic(&args.out, &png)?;
    eprintln!("wrote {} ({w}x{h}) at t = {time} s", args.out.display());
    Ok(())
}
