//! The app as a web page sees it: links that open an exact experiment (read at start,
//! and by `window.pendulab.load`), the state `window.pendulab.state()` returns, and the
//! link of the settings in force (*Copy link*). Plain code, the same on every target, so
//! the desktop tests it too.

use super::worker::Speed;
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
                default_preset(),
                pendulab_core::preset::SHIPPED[0].name.to_string(),
            )),
            message: Some(format!(
                "the link could not be opened ({why}): showing the default preset"
            )),
            ..Default::default()
        },
    }
}

/// The default preset (the first shipped one).
pub fn default_preset() -> pendulab_core::preset::Preset {
    pendulab_core::preset::Preset::from_toml(
        pendulab_core::preset::SHIPPED[0].text,
        pendulab_core::preset::SHIPPED[0].name,
        &[],
    )
    .expect("shipped presets are valid")
}

/// How a window opens (`pendulab app`, a link): a preset, playing or not, at a speed.
#[derive(Default)]
pub struct Launch {
    /// The preset and its label (none: the last session, or the default).
    pub preset: Option<(pendulab_core::preset::Preset, String)>,
    /// Start playing at once.
    pub play: bool,
    /// Speed to start at.
    pub speed: Option<Speed>,
    /// Start in presentation mode.
    pub present: bool,
    /// Play to this simulated time at once and pause there (a link's `until`).
    pub until: Option<f64>,
    /// A message for the message line (why a link could not be opened, or what of it
    /// was left out).
    pub message: Option<String>,
    /// Open this lesson (its name) at this step (from 1), and start it.
    pub lesson: Option<(String, usize)>,
    /// A lesson file to offer first (`pendulab app --lesson FILE`).
    pub lesson_file: Option<Box<pendulab_lab::lesson::Lesson>>,
}

/// The launch a fragment asks for, or why it cannot be. A `set=` that cannot be applied
/// is left out, the named preset kept, and the message says which and why.
pub fn opened(fragment: &str) -> Result<(Launch, Link), String> {
    let link = Link::parse(fragment)?;
    let speed = link.speed.as_deref().map(parse_speed).transpose()?;
    let (preset, label, message) = match link.preset() {
        Ok((p, l)) => (p, l, None),
        Err(whole) => {
            // Keep the overrides that apply, in order; the preset itself must open.
            let bare = Link {
                sets: Vec::new(),
                ..link.clone()
            };
            let Ok(_) = bare.preset() else {
                return Err(whole.to_string());
            };
            let mut kept = bare.clone();
            let mut left_out: Vec<(String, String)> = Vec::new();
            for s in &link.sets {
                let mut more = kept.clone();
                more.sets.push(s.clone());
                match more.preset() {
                    Ok(_) => kept = more,
                    Err(e) => left_out.push((s.clone(), e.to_string())),
                }
            }
            let (p, l) = kept.preset().map_err(|e| e.to_string())?;
            let (first, why) = &left_out[0];
            let more = match left_out.len() {
                1 => String::new(),
                n => format!(" (and {} more)", n - 1),
            };
            // The reason names the field; the preset's name before it is the link's own.
            let why = why.find("field `").map_or(why.as_str(), |i| &why[i..]);
            let msg = format!(
                "left out the link's set={}{more}: {why}",
                pendulab_lab::input::shown(first)
            );
            (p, l, Some(msg))
        }
    };
    Ok((
        Launch {
            preset: Some((preset, label)),
            play: link.play,
            speed,
            until: link.until,
            message,
            lesson: link.lesson.clone().map(|n| (n, link.step.unwrap_or(1))),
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
            pendulab_lab::input::shown(text)
        )),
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
            ("ecp505-stabilize", &default_preset())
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
    fn a_bad_override_is_left_out_and_the_named_preset_kept_with_the_reason() {
        let l = launch_from_link(
            "#preset=cart-pole-stabilize&set=plant.m2%3D1.0&set=controller.tau_c%3D0.9&play",
        );
        let (p, label) = l.preset.unwrap();
        assert_eq!(label, "cart-pole-stabilize");
        assert_eq!(p.machine.id, "cart-pole");
        assert_eq!(p.controller.tau_c, 0.9, "the good override is kept");
        assert!(l.play);
        let m = l.message.unwrap();
        assert!(
            m.contains("set=plant.m2=1.0") && m.contains("left out") && m.contains("plant.m2"),
            "{m}"
        );
        assert!(m.chars().count() <= 200, "{m}");
        let l = launch_from_link("#lesson=02-one-decision&step=2");
        assert_eq!(l.lesson, Some(("02-one-decision".to_string(), 2)));
    }
}
