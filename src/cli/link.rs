//! `pendulab link`: print the web app's link that opens a preset with overrides, exactly
//! as the app's *Copy link* writes it (the same [`pendulab_lab::link::Link`]).

use super::PresetArgs;
use clap::Args;
use pendulab_lab::input::{shown, BadInput};
use pendulab_lab::link::{Link, MAX_FRAGMENT};

/// `pendulab link PRESET [--set ...] [--base URL]`.
#[derive(Args, Debug)]
pub struct LinkArgs {
    #[command(flatten)]
    pub preset: PresetArgs,
    /// The web app's address (where `dist/` is served); default: `PENDULAB_WEB_URL`.
    #[arg(long, value_name = "URL")]
    pub base: Option<String>,
    /// The link starts the run.
    #[arg(long)]
    pub play: bool,
    /// The run's speed: a multiple of real time in [0.1, 10], or `max`.
    #[arg(long, value_name = "SPEED", allow_hyphen_values = true)]
    pub speed: Option<String>,
    /// Play to this simulated time at once and pause there (seconds).
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    pub until: Option<String>,
}

/// The site's address: `http(s)://` or `file://`, without a fragment or spaces.
fn base(args: &LinkArgs) -> anyhow::Result<String> {
    let (b, from) = match (&args.base, pendulab_lab::link::web_base()) {
        (Some(b), _) => (b.trim().to_string(), "--base"),
        (None, Some(b)) => (b, "PENDULAB_WEB_URL"),
        (None, None) => {
            return Err(BadInput(
                "a link needs the web app's address: give --base URL (where dist/ is served) or set PENDULAB_WEB_URL".into(),
            )
            .into())
        }
    };
    // A scheme is case-insensitive (`HTTPS://`); an address needs more than one.
    let lower = b.to_ascii_lowercase();
    let scheme = ["http://", "https://", "file://"]
        .iter()
        .find(|s| lower.starts_with(**s));
    let rest = scheme.map_or("", |s| &b[s.len()..]);
    let bad = scheme.is_none()
        || rest.is_empty()
        || b.contains('#')
        || b.chars().any(|c| c.is_whitespace() || c.is_control());
    if bad {
        return Err(BadInput(format!(
            "{from} {}: an address starting with http://, https:// or file:// and a host or path, without `#`, spaces or control characters",
            shown(&b)
        ))
        .into());
    }
    Ok(b)
}

/// Print the link.
pub fn run(args: LinkArgs) -> anyhow::Result<()> {
    let base = base(&args)?;
    // Validated exactly as `run` validates it.
    let preset = args.preset.load(&[])?;
    let mut link = if pendulab_core::preset::shipped(&args.preset.preset).is_some() {
        Link {
            preset: Some(args.preset.preset.clone()),
            sets: args.preset.sets.clone(),
            ..Default::default()
        }
    } else {
        // A file: the link carries the preset whole, its overrides applied.
        Link::of(&preset, "")
    };
    link.play = args.play;
    if let Some(s) = &args.speed {
        crate::app::page::parse_speed(s).map_err(|e| BadInput(format!("--{e}")))?;
        link.speed = Some(s.trim().to_string());
    }
    if let Some(t) = &args.until {
        let parsed = Link::parse(&format!("until={}", pendulab_lab::link::encode(t)))
            .map_err(|e| BadInput(format!("--{e}")))?;
        link.until = parsed.until;
    }
    let mut fragment = link.fragment();
    if fragment.len() > MAX_FRAGMENT && link.preset.is_none() {
        // A preset carried whole whose description makes it too long for the page: the
        // description goes (it changes no number of the run), and the user is told.
        let mut short = preset.clone();
        short.description.clear();
        let mut shorter = Link::of(&short, "");
        shorter.play = link.play;
        shorter.speed = link.speed.clone();
        shorter.until = link.until;
        let f = shorter.fragment();
        if f.len() <= MAX_FRAGMENT {
            eprintln!(
                "warning: the preset's description is left out of the link ({} bytes with it, more than the page reads: {MAX_FRAGMENT})",
                fragment.len()
            );
            fragment = f;
        }
    }
    if fragment.len() > MAX_FRAGMENT {
        return Err(BadInput(format!(
            "the link would be {} bytes, more than the web app reads ({MAX_FRAGMENT}): a preset this large (its disturbances, its targets) cannot travel in a link; share the file instead",
            fragment.len()
        ))
        .into());
    }
    println!("{base}{fragment}");
    Ok(())
}
