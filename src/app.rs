//! The desktop app (placeholder until the app lands).

/// Open the desktop app on the default preset.
pub fn run_native() -> anyhow::Result<()> {
    anyhow::bail!("the desktop app is not built yet")
}
