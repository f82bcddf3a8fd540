//! Links that open an exact experiment in the web app: the page's URL fragment.
//!
//! `#preset=cart-pole-swing-up&set=controller.tau_c%3D0.8&set=...&play&speed=0.5&until=3`
//! names a shipped preset and `--set` overrides (the same validation, the same messages);
//! `#toml=<base64url>` carries a whole preset instead (a saved or branched one, its
//! initial state and start time included). `play` starts the run, `speed` sets its speed,
//! `until=T` plays to simulated time `T` at once and pauses there. The desktop app, the
//! web page and `pendulab link` all write and read them here.

use base64::Engine;
use pendulab_core::preset::{Preset, PresetError};

/// What a link holds.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Link {
    /// A shipped preset's name (`preset=`), or none with `toml`.
    pub preset: Option<String>,
    /// A whole preset's TOML (`toml=`).
    pub toml: Option<String>,
    /// `--set` overrides, in order (`set=`).
    pub sets: Vec<String>,
    /// Start playing.
    pub play: bool,
    /// `speed=`: a multiple of real time, or `max`, as text.
    pub speed: Option<String>,
    /// `until=T`: play to this simulated time at once and pause there.
    pub until: Option<f64>,
    /// `lesson=NAME`: open this lesson (a shipped lesson's name) ...
    pub lesson: Option<String>,
    /// ... at this step (`step=N`, from 1; the first when not given).
    pub step: Option<usize>,
}

/// Longest fragment read (a preset's TOML is a few kilobytes).
pub const MAX_FRAGMENT: usize = 256 * 1024;

/// `%`-encode everything but unreserved characters.
pub fn encode(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for b in s.bytes() {
        match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'_' | b'.' | b'~' => {
                out.push(b as char)
            }
            _ => out.push_str(&format!("%{b:02X}")),
        }
    }
    out
}

/// Undo `%`-encoding (and `+` as a space); refuses broken escapes and non-UTF-8.
pub fn decode(s: &str) -> Result<String, String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'%' => {
                let hex = s
                    .get(i + 1..i + 3)
                    .and_then(|h| u8::from_str_radix(h, 16).ok())
                    .ok_or_else(|| {
                        format!("`{}` is a broken %-escape", &s[i..(i + 3).min(s.len())])
                    })?;
                out.push(hex);
                i += 3;
            }
            b'+' => {
                out.push(b' ');
                i += 1;
            }
            c => {
                out.push(c);
                i += 1;
            }
        }
    }
    String::from_utf8(out).map_err(|_| "the link is not UTF-8 text".to_string())
}

impl Link {
    /// Read a fragment (with or without its `#`).
    pub fn parse(fragment: &str) -> Result<Self, String> {
        let f = fragment.strip_prefix('#').unwrap_or(fragment);
        if f.len() > MAX_FRAGMENT {
            return Err(format!(
                "the link's fragment is {} bytes, more than a preset can be ({MAX_FRAGMENT})",
                f.len()
            ));
        }
        let mut link = Link::default();
        for part in f.split('&').filter(|p| !p.is_empty()) {
            let (key, value) = match part.split_once('=') {
                Some((k, v)) => (k, Some(decode(v)?)),
                None => (part, None),
            };
            let need =
                |v: Option<String>| v.ok_or_else(|| format!("`{key}` needs a value (`{key}=...`)"));
            match key {
                "preset" => link.preset = Some(need(value)?),
                "toml" => {
                    let text = need(value)?;
                    let bytes = base64::engine::general_purpose::URL_SAFE_NO_PAD
                        .decode(text.trim_end_matches('='))
                        .map_err(|e| format!("`toml` is not base64url: {e}"))?;
                    link.toml = Some(
                        String::from_utf8(bytes)
                            .map_err(|_| "`toml` is not UTF-8 text".to_string())?,
                    );
                }
                "set" => link.sets.push(need(value)?),
                "play" => link.play = true,
                "speed" => link.speed = Some(need(value)?),
                "until" => {
                    let v = need(value)?;
                    let t: f64 = v
                        .trim()
                        .parse()
                        .map_err(|_| format!("until={}: not a number", crate::input::shown(&v)))?;
                    if !(t.is_finite() && (0.0..=1e5).contains(&t)) {
                        return Err(format!(
                            "until={}: must be a time in [0, 1e5] s",
                            crate::input::shown(&v)
                        ));
                    }
                    link.until = Some(t);
                }
                "lesson" => link.lesson = Some(need(value)?),
                "step" => {
                    let v = need(value)?;
                    let n = v
                        .trim()
                        .parse::<usize>()
                        .ok()
                        .filter(|n| (1..=1000).contains(n))
                        .ok_or_else(|| {
                            format!(
                                "step={}: a step's number, from 1",
                                crate::input::shown(&v)
                            )
                        })?;
                    link.step = Some(n);
                }
                other => {
                    return Err(format!(
                    "`{}` is not part of a pendulab link (preset, toml, set, play, speed, until, lesson, step)",
                    crate::input::escape(other)
                ))
                }
            }
        }
        if link.preset.is_some() && link.toml.is_some() {
            return Err("a link gives `preset` or `toml`, not both".into());
        }
        if link.step.is_some() && link.lesson.is_none() {
            return Err("`step` needs the `lesson` it is a step of (`lesson=NAME&step=N`)".into());
        }
        Ok(link)
    }

    /// The fragment, with its `#`.
    pub fn fragment(&self) -> String {
        let mut parts = Vec::new();
        if let Some(p) = &self.preset {
            parts.push(format!("preset={}", encode(p)));
        }
        if let Some(t) = &self.toml {
            parts.push(format!(
                "toml={}",
                base64::engine::general_purpose::URL_SAFE_NO_PAD.encode(t.as_bytes())
            ));
        }
        for s in &self.sets {
            parts.push(format!("set={}", encode(s)));
        }
        if self.play {
            parts.push("play".into());
        }
        if let Some(s) = &self.speed {
            parts.push(format!("speed={}", encode(s)));
        }
        if let Some(t) = self.until {
            parts.push(format!("until={}", pendulab_core::fmt::number(t)));
        }
        if let Some(l) = &self.lesson {
            parts.push(format!("lesson={}", encode(l)));
        }
        if let Some(n) = self.step {
            parts.push(format!("step={n}"));
        }
        format!("#{}", parts.join("&"))
    }

    /// The preset the link opens (validated as `--set` validates), and its label.
    pub fn preset(&self) -> Result<(Preset, String), PresetError> {
        match (&self.preset, &self.toml) {
            (_, Some(text)) => {
                Preset::from_toml(text, "the link's preset", &self.sets).map(|p| (p, "link".into()))
            }
            (Some(name), None) => {
                // Shipped presets only: a link cannot read the visitor's files.
                if pendulab_core::preset::shipped(name).is_none() {
                    return Err(PresetError::Unknown {
                        name: crate::input::escape(name),
                        suggestion: pendulab_core::preset::shipped::suggestion(name),
                        count: pendulab_core::preset::SHIPPED.len(),
                    });
                }
                Preset::load(name, &self.sets).map(|p| (p, name.clone()))
            }
            (None, None) => {
                let name = pendulab_core::preset::SHIPPED[0].name;
                Preset::load(name, &self.sets).map(|p| (p, name.to_string()))
            }
        }
    }

    /// The link of the settings in force: the shipped preset they came from by name, with
    /// the `--set` overrides that make them from it (checked to make them bit for bit),
    /// else the whole preset (its initial state and start time too).
    pub fn of(preset: &Preset, label: &str) -> Self {
        if let Some(base) = preset.base(label) {
            if let Some(sets) = preset.overrides_from(base) {
                return Link {
                    preset: Some(base.name.to_string()),
                    sets,
                    ..Default::default()
                };
            }
        }
        Link {
            toml: Some(preset.to_toml()),
            ..Default::default()
        }
    }
}

/// The address of the web app when the user has given one (`PENDULAB_WEB_URL`).
pub fn web_base() -> Option<String> {
    std::env::var("PENDULAB_WEB_URL")
        .ok()
        .map(|s| s.trim().trim_end_matches('#').to_string())
        .filter(|s| !s.is_empty())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_link_round_trips_and_reads_as_the_issue_writes_it() {
        let l = Link::parse(
            "#preset=cart-pole-swing-up&set=controller.tau_c%3D0.8&set=plant.mc%3D1.2&play&speed=0.5&until=2.5",
        )
        .unwrap();
        assert_eq!(l.preset.as_deref(), Some("cart-pole-swing-up"));
        assert_eq!(l.sets, ["controller.tau_c=0.8", "plant.mc=1.2"]);
        assert!(l.play);
        assert_eq!(l.speed.as_deref(), Some("0.5"));
        assert_eq!(l.until, Some(2.5));
        assert_eq!(Link::parse(&l.fragment()).unwrap(), l);
        let lesson = Link::parse("#lesson=01-feedback-linearisation&step=2").unwrap();
        assert_eq!(
            (lesson.lesson.as_deref(), lesson.step),
            (Some("01-feedback-linearisation"), Some(2))
        );
        assert_eq!(Link::parse(&lesson.fragment()).unwrap(), lesson);
        let (p, label) = l.preset().unwrap();
        assert_eq!(
            (p.controller.tau_c, label.as_str()),
            (0.8, "cart-pole-swing-up")
        );
    }

    #[test]
    fn a_whole_preset_travels_exactly_in_toml() {
        let mut p = Preset::load("ecp505-disturbance", &[]).unwrap();
        p.initial[2] = 0.123456789012345;
        p.start_time = 2.3;
        p.disturbances.clear();
        let l = Link::of(&p, "ecp505-disturbance");
        assert!(
            l.toml.is_some(),
            "a change no override can write (disturbances removed): carried whole"
        );
        let back = Link::parse(&l.fragment()).unwrap().preset().unwrap().0;
        assert_eq!(back, p, "bit for bit");
        let pristine = Preset::load("ecp505-stabilize", &[]).unwrap();
        assert_eq!(
            Link::of(&pristine, "ecp505-stabilize").fragment(),
            "#preset=ecp505-stabilize"
        );
    }

    #[test]
    fn a_changed_shipped_preset_travels_as_its_name_and_overrides() {
        let f = "#preset=cart-pole-stabilize&set=controller.tau_c%3D0.9";
        let (p, label) = Link::parse(f).unwrap().preset().unwrap();
        assert_eq!(Link::of(&p, &label).fragment(), f);
        let mut q = p.clone();
        q.initial[2] = 0.123456789012345;
        q.start_time = 2.3;
        let l = Link::of(&q, "lesson: a step");
        assert_eq!(l.preset.as_deref(), Some("cart-pole-stabilize"));
        assert_eq!(Link::parse(&l.fragment()).unwrap().preset().unwrap().0, q);
    }

    #[test]
    fn bad_links_say_what_is_wrong() {
        for (f, why) in [
            ("#preset=nope", "unknown preset `nope`"),
            ("#preset=ecp505-stabilize&set=plant.m1%3D-1", "plant.m1"),
            ("#toml=%%%", "broken %-escape"),
            ("#toml=@@@", "not base64url"),
            ("#wat=1", "not part of a pendulab link"),
            ("#until=-1", "until=-1"),
            ("#preset=a&toml=YQ", "not both"),
            ("#lesson=x&step=0", "step=0"),
            ("#step=2", "needs the `lesson`"),
        ] {
            let e = Link::parse(f).and_then(|l| l.preset().map(|_| ()).map_err(|e| e.to_string()));
            let e = e.unwrap_err();
            assert!(e.contains(why), "{f}: {e}");
        }
    }
}
