//! The tools: windows over the run that each own their state and draw themselves (the
//! inspector, the lessons, the comparison's prompt, the keys overlay) and the Analysis
//! tab; what they ask for comes back as requests.

use super::analysis_tab::AnalysisTab;
use super::compare::{CompareOutcome, ComparePrompt};
use super::inspector::Inspector;
use super::lessons::Lessons;
use super::request::Request;
use super::run::Run;

/// The tools' state.
#[derive(Default)]
pub struct Tools {
    /// Inside a decision.
    pub inspector: Inspector,
    /// The lessons, the step shown and the steps done.
    pub lessons: Lessons,
    /// The Analysis tab.
    pub analysis: AnalysisTab,
    /// Is the Analysis tab shown (instead of the live scene and plots)?
    pub analysis_shown: bool,
    /// The open *Compare with...* window, if any.
    pub compare_prompt: Option<ComparePrompt>,
    /// The keys overlay is open.
    pub keys_shown: bool,
    /// Record the scene only (not the whole window).
    pub record_scene_only: bool,
}

impl Tools {
    /// The windows that ask something (the comparison's prompt) and the keys overlay,
    /// drawn before the window's panels.
    pub fn prompts(&mut self, ctx: &egui::Context, run: &Run) -> Vec<Request> {
        let mut out = Vec::new();
        if let Some(mut prompt) = self.compare_prompt.take() {
            match prompt.ui(ctx, run.preset(), run.compare.is_some()) {
                CompareOutcome::Open => self.compare_prompt = Some(prompt),
                CompareOutcome::Cancelled => {}
                CompareOutcome::Remove => out.push(Request::StopComparing),
                CompareOutcome::Apply(with) => {
                    // The window stays open until the run part accepts the overrides.
                    self.compare_prompt = Some(prompt);
                    out.push(Request::CompareWith(with));
                }
            }
        }
        super::keys::overlay(ctx, &mut self.keys_shown);
        out
    }

    /// The lessons and the inspector, over the window's panels (`scrub`: the scrubbed
    /// time; `timing`: show wall times).
    pub fn windows(
        &mut self,
        ctx: &egui::Context,
        run: &Run,
        scrub: Option<f64>,
        timing: bool,
    ) -> Vec<Request> {
        let mut out = Vec::new();
        out.extend(self.lessons.window(ctx, &run.main, run.time));
        out.extend(self.inspector.window(ctx, run, scrub, timing));
        out
    }

    /// Does a tool's window take the keys (Enter, Esc)?
    pub fn asking(&self) -> bool {
        self.compare_prompt.is_some()
    }
}
