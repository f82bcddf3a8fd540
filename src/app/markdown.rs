//! Markdown as egui text, for the lessons: headings, paragraphs, emphasis, strong text,
//! inline code and code blocks, bullet and numbered lists, rules and links (as text).
//! Math is shown as written. Parsed by `pulldown-cmark`; drawn here in a few lines of
//! egui, which costs the web build a tenth of a full Markdown viewer's size.

use egui::text::{LayoutJob, TextFormat};
use egui::{Color32, FontId, RichText, Ui};
use pulldown_cmark::{Event, HeadingLevel, Parser, Tag, TagEnd};

/// The text style in force while walking the events.
#[derive(Default)]
struct Style {
    emphasis: u32,
    strong: u32,
    link: u32,
    heading: Option<HeadingLevel>,
}

struct Writer<'u> {
    ui: &'u mut Ui,
    job: LayoutJob,
    style: Style,
    /// Open lists: the next number of an ordered one, `None` for bullets.
    lists: Vec<Option<u64>>,
    code: Option<String>,
}

impl Writer<'_> {
    fn format(&self, code: bool) -> TextFormat {
        let v = self.ui.visuals();
        let size = match self.style.heading {
            Some(HeadingLevel::H1) => 20.0,
            Some(HeadingLevel::H2) => 17.0,
            Some(_) => 15.0,
            None => 13.5,
        };
        let strong = self.style.strong > 0 || self.style.heading.is_some();
        TextFormat {
            font_id: if code {
                FontId::monospace(size * 0.93)
            } else {
                FontId::proportional(size)
            },
            color: if strong {
                v.strong_text_color()
            } else if self.style.link > 0 {
                v.hyperlink_color
            } else {
                v.text_color()
            },
            background: if code {
                v.code_bg_color
            } else {
                Color32::TRANSPARENT
            },
            italics: self.style.emphasis > 0,
            underline: if self.style.link > 0 {
                egui::Stroke::new(1.0, v.hyperlink_color)
            } else {
                egui::Stroke::NONE
            },
            ..Default::default()
        }
    }

    fn text(&mut self, s: &str, code: bool) {
        let f = self.format(code);
        self.job.append(s, 0.0, f);
    }

    fn flush(&mut self) {
        if self.job.sections.is_empty() {
            return;
        }
        let mut job = std::mem::take(&mut self.job);
        job.wrap.max_width = self.ui.available_width();
        self.ui.label(job);
    }
}

/// Draw `text` (Markdown) into `ui`.
pub fn show(ui: &mut Ui, text: &str) {
    let mut w = Writer {
        ui,
        job: LayoutJob::default(),
        style: Style::default(),
        lists: Vec::new(),
        code: None,
    };
    for event in Parser::new(text) {
        match event {
            Event::Start(Tag::Heading { level, .. }) => {
                w.flush();
                w.style.heading = Some(level);
            }
            Event::End(TagEnd::Heading(_)) => {
                w.flush();
                w.style.heading = None;
            }
            Event::End(TagEnd::Paragraph) => {
                w.flush();
                w.ui.add_space(4.0);
            }
            Event::Start(Tag::List(start)) => {
                w.flush();
                w.lists.push(start);
            }
            Event::End(TagEnd::List(_)) => {
                w.flush();
                w.lists.pop();
                if w.lists.is_empty() {
                    w.ui.add_space(4.0);
                }
            }
            Event::Start(Tag::Item) => {
                w.flush();
                let depth = w.lists.len().saturating_sub(1);
                let marker = match w.lists.last_mut() {
                    Some(Some(n)) => {
                        *n += 1;
                        format!("{}. ", *n - 1)
                    }
                    _ => "- ".to_string(),
                };
                w.text(&format!("{}{marker}", "    ".repeat(depth)), false);
            }
            Event::End(TagEnd::Item) => w.flush(),
            Event::Start(Tag::CodeBlock(_)) => {
                w.flush();
                w.code = Some(String::new());
            }
            Event::End(TagEnd::CodeBlock) => {
                if let Some(code) = w.code.take() {
                    egui::Frame::new()
                        .fill(w.ui.visuals().code_bg_color)
                        .inner_margin(6.0)
                        .corner_radius(4.0)
                        .show(w.ui, |ui| {
                            ui.label(RichText::new(code.trim_end()).monospace());
                        });
                    w.ui.add_space(4.0);
                }
            }
            Event::Start(Tag::Emphasis) => w.style.emphasis += 1,
            Event::End(TagEnd::Emphasis) => w.style.emphasis -= 1,
            Event::Start(Tag::Strong) => w.style.strong += 1,
            Event::End(TagEnd::Strong) => w.style.strong -= 1,
            Event::Start(Tag::Link { .. }) => w.style.link += 1,
            Event::End(TagEnd::Link) => w.style.link -= 1,
            Event::Text(t) => match w.code.as_mut() {
                Some(code) => code.push_str(&t),
                None => w.text(&t, false),
            },
            Event::Code(t) | Event::InlineMath(t) | Event::DisplayMath(t) => w.text(&t, true),
            Event::SoftBreak => w.text(" ", false),
            Event::HardBreak => w.text("\n", false),
            Event::Rule => {
                w.flush();
                w.ui.separator();
            }
            Event::Html(t) | Event::InlineHtml(t) => w.text(&t, false),
            _ => {}
        }
    }
    w.flush();
}
