//! Headless rendering into PNG images: offscreen wgpu through egui_kittest's renderer,
//! no window and no display needed (Mesa's software rasterisers lavapipe or llvmpipe do
//! on a machine without a GPU). The `screenshot` command, the analyses' plots and the
//! tests all render through here.

use anyhow::Result;

/// Give Mesa a runtime folder of its own when the environment has none (a headless
/// machine, CI, a cron job): without one, its window-system code prints "error:
/// XDG_RUNTIME_DIR is invalid or not set" on every device it opens, burying the one
/// line a refusal is. The folder is private (0700) and made once per process.
pub fn ensure_runtime_dir() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let valid = std::env::var_os("XDG_RUNTIME_DIR")
            .map(std::path::PathBuf::from)
            .is_some_and(|p| p.is_absolute() && p.is_dir());
        if valid {
            return;
        }
        let dir = std::env::temp_dir().join(format!("pendulab-runtime-{}", uid()));
        if std::fs::create_dir_all(&dir).is_ok() {
            #[cfg(unix)]
            {
                use std::os::unix::fs::PermissionsExt;
                let _ = std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700));
            }
            // Set before any renderer thread exists (it is read when a device opens).
            std::env::set_var("XDG_RUNTIME_DIR", &dir);
        }
    });
}

/// The user's id (the runtime folder is per user, as the system's would be).
fn uid() -> u32 {
    #[cfg(unix)]
    {
        // SAFETY: getuid has no preconditions and cannot fail.
        unsafe { libc::getuid() }
    }
    #[cfg(not(unix))]
    {
        0
    }
}

/// Fail loudly, naming the package to install, when wgpu finds no adapter at all.
pub fn ensure_adapter() -> Result<()> {
    ensure_runtime_dir();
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

/// Are all of this machine's graphics adapters software rasterisers (or is there none)?
pub fn software_only() -> bool {
    ensure_runtime_dir();
    let instance = wgpu::Instance::default();
    let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
    adapters
        .iter()
        .all(|a| a.get_info().device_type == wgpu::DeviceType::Cpu)
}

/// A harness that renders an eframe app offscreen at 1 pixel per point.
pub fn app_harness<A: eframe::App + 'static>(
    app: A,
    (width, height): (u32, u32),
) -> Result<egui_kittest::Harness<'static, A>> {
    ensure_adapter()?;
    Ok(egui_kittest::Harness::builder()
        .with_size(egui::vec2(width as f32, height as f32))
        .with_pixels_per_point(1.0)
        .wgpu()
        .build_eframe(|_cc| app))
}

/// Render `app` in a window of `width` x `height` pixels.
pub fn render_app<A: eframe::App + 'static>(app: A, size: (u32, u32)) -> Result<image::RgbaImage> {
    let mut harness = app_harness(app, size)?;
    // A few passes let panels and plots settle their layout.
    harness.run_steps(4);
    harness
        .render()
        .map_err(|e| anyhow::anyhow!("rendering failed: {e}"))
}

/// Render what `draw` puts in a central panel of `width` x `height` pixels.
pub fn render_ui(
    (width, height): (u32, u32),
    mut draw: impl FnMut(&mut egui::Ui) + 'static,
) -> Result<image::RgbaImage> {
    ensure_adapter()?;
    let mut harness = egui_kittest::Harness::builder()
        .with_size(egui::vec2(width as f32, height as f32))
        .with_pixels_per_point(1.0)
        .wgpu()
        .build_ui(move |ui| {
            egui::CentralPanel::default().show(ui, |ui| draw(ui));
        });
    harness.run_steps(3);
    harness
        .render()
        .map_err(|e| anyhow::anyhow!("rendering failed: {e}"))
}

pub use crate::video::{from_color_image, png};
