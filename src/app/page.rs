//! The app as a web page sees it: links that open an exact experiment (read at start,
//! and by `window.pendulab.load`), the state `window.pendulab.state()` returns, and the
//! link of the settings in force (*Copy link*). Plain code, the same on every target, so
//! the desktop tests it too.

use super::worker::Command;
use super::{Launch, PendulabApp, Speed};
use pendulab_lab::link::Link;

/// How a window opens from a link's fragment: its preset, play, speed and `until`; a
/// fragment that cannot be opened gives the default preset and the reason.
pub fn launch_from_link(fragment: &str) -> Launch {
    let f = fragment.strip_prefix('#').unwrap_or(fragment);
    if f.is_empty() {
        return Launch::default();
    }
    match opened(fragment) {
        Ok((launch, _)) => launch,
        // The default preset itself, not the last session's: the link asked for an
        // experiment, and the page says which one it shows instead.
        Err(why) => Launch {
            preset: Some((
                super::default_preset(),
                pendulab_core::preset::SHIPPED[0].name.to_string(),
            )),
            message: Some(format!(
                "the link could not be opened ({why}): showing the default preset"
            )),
            ..Default::default()
        },
    }
}

/// The launch a fragment asks for, or why it cannot be.
fn opened(fragment: &str) -> Result<(Launch, Link), String> {
    let link = Link::parse(fragment)?;
    let (preset, label) = link.preset().map_err(|e| e.to_string())?;
    let speed = link.speed.as_deref().map(parse_speed).transpose()?;
    Ok((
        Launch {
            preset: Some((preset, label)),
            play: link.play,
            speed,
            until: link.until,
            ..Default::default()
        },
        link,
    ))
}

/// A link's `speed`: a multiple of real time in [0.1, 10], or `max`.
pub fn parse_speed(text: &str) -> Result<Speed, String> {
    if text.trim().eq_ignore_ascii_case("max") {
        return Ok(Speed::Max);
    }
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && (0.1..=10.0).contains(&v) => Ok(Speed::Times(v)),
        _ => Err(format!(
            "speed={}: a multiple of real time in [0.1, 10], or max",
            pendulab_lab::input::escape(text)
        )),
    }
}

/// The address links start with: the page's own (without its fragment) on the web, the
/// site's address the user gave (`PENDULAB_WEB_URL`) on the desktop.
pub fn link_base() -> Option<String> {
    #[cfg(target_arch = "wasm32")]
    {
        let l = web_sys::window()?.location();
        let href = l.href().ok()?;
        Some(href.split('#').next().unwrap_or(&href).to_string())
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        pendulab_lab::link::web_base()
    }
}

impl PendulabApp {
    /// Open a link's fragment in this window, as a fresh run; one that cannot be opened
    /// opens the default preset, and the reason goes to the message line.
    pub fn open_link(&mut self, fragment: &str) -> Result<(), String> {
        match opened(fragment) {
            Ok((launch, _)) => {
                let (preset, label) = launch.preset.expect("a link names a preset");
                self.scrub = None;
                self.preset_label = label;
                self.reset_to(preset);
                if let Some(s) = launch.speed {
                    self.speed = s;
                    self.send(Command::Speed(s));
                }
                if let Some(t) = launch.until {
                    self.send(Command::RunUntil(t));
                    self.playing = true;
                } else if launch.play {
                    self.send(Command::Play);
                    self.playing = true;
                }
                self.message = Some((format!("opened the link ({})", self.preset_label), false));
                Ok(())
            }
            Err(why) => {
                let d = super::default_preset();
                self.preset_label = pendulab_core::preset::SHIPPED[0].name.to_string();
                self.reset_to(d);
                let msg =
                    format!("the link could not be opened ({why}): showing the default preset");
                self.message = Some((msg.clone(), true));
                Err(msg)
            }
        }
    }

    /// The link of the settings in force (a branch's initial state and start time
    /// included), after `base` (the page's address).
    pub fn link(&self, base: &str) -> String {
        format!(
            "{base}{}",
            Link::of(&self.preset, &self.preset_label).fragment()
        )
    }

    /// Put the link of the settings in force on the clipboard, or say why there is none.
    pub fn copy_link(&mut self, ctx: &egui::Context) {
        match link_base() {
            Some(base) => {
                let link = self.link(&base);
                ctx.copy_text(link.clone());
                self.message = Some((
                    format!("copied the link ({} characters)", link.len()),
                    false,
                ));
            }
            None => {
                self.message = Some((
                    "Copy link needs the web app's address: set PENDULAB_WEB_URL to it".into(),
                    true,
                ))
            }
        }
    }

    /// What `window.pendulab.state()` returns: the preset's label, the machine, the
    /// simulated time, the state in the CSV's column order (full precision), the status,
    /// whether it plays, the speed and the settings in force as preset TOML; with the
    /// message line's text and the frames drawn (for course pages and tests).
    pub fn page_state(&self) -> serde_json::Value {
        let n = 2 * self.preset.machine.dof();
        serde_json::json!({
            "preset": self.preset_label,
            "machine": self.preset.machine.id,
            "t": self.time,
            "x": self.state.as_slice()[..n].to_vec(),
            "status": self.status_text(),
            "playing": self.playing,
            "speed": self.speed.label(),
            "settings": self.preset.to_toml(),
            "message": self.message.as_ref().map(|m| m.0.clone()),
            "frames": self.frames_drawn,
            "frame_cpu_ms": self.frame_cpu.map(|c| f64::from(c) * 1e3),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bad_link_opens_the_default_preset_with_its_reason() {
        let l = launch_from_link("#preset=nope&play");
        let (p, label) = l.preset.unwrap();
        assert_eq!(
            (label.as_str(), &p),
            ("ecp505-stabilize", &super::super::default_preset())
        );
        assert!(!l.play);
        let m = l.message.unwrap();
        assert!(
            m.contains("unknown preset `nope`") && m.contains("default preset"),
            "{m}"
        );
        let l = launch_from_link(
            "#preset=cart-pole-swing-up&set=controller.tau_c%3D0.8&play&speed=0.5",
        );
        let (p, label) = l.preset.unwrap();
        assert_eq!(
            (label.as_str(), p.controller.tau_c),
            ("cart-pole-swing-up", 0.8)
        );
        assert!(l.play);
        assert_eq!(l.speed, Some(Speed::Times(0.5)));
        assert!(launch_from_link("").preset.is_none() && launch_from_link("").message.is_none());
        assert!(launch_from_link("#speed=100")
            .message
            .unwrap()
            .contains("speed=100"));
    }

    #[test]
    fn a_link_played_until_a_time_holds_the_state_run_gives_there() {
        let mut app = PendulabApp::headless(super::super::default_preset(), "x");
        app.open_link("#preset=ecp505-disturbance&until=2.5")
            .unwrap();
        for _ in 0..1000 {
            app.absorb_batches_now();
            if !app.inline_worker().unwrap().running_until() {
                break;
            }
        }
        app.absorb_batches_now();
        let p = pendulab_core::preset::Preset::load("ecp505-disturbance", &[]).unwrap();
        let mut sim = p.build();
        let mut rec = pendulab_core::Records::default();
        sim.run_until(2.5, &mut rec);
        assert_eq!(app.time, sim.time());
        let s = app.page_state();
        let x: Vec<f64> = serde_json::from_value(s["x"].clone()).unwrap();
        assert_eq!(x, sim.state().as_slice()[..4].to_vec(), "bit for bit");
        assert_eq!(s["playing"], false);
        assert_eq!(s["preset"], "ecp505-disturbance");
    }
}
