//! Headless screenshots (placeholder).

/// `pendulab screenshot`.
pub fn run(_args: crate::cli::ScreenshotArgs) -> anyhow::Result<()> {
    anyhow::bail!("screenshots are not built yet")
}
