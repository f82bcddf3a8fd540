//! `pendulab link`: the link it prints opens exactly the preset `run` would simulate, and
//! bad input is refused as `run` refuses it.

use pendulab_core::preset::Preset;
use pendulab_lab::link::Link;
use std::process::{Command, Output};

fn pendulab(args: &[&str], web_url: Option<&str>) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_pendulab"));
    c.args(args).env_remove("PENDULAB_WEB_URL");
    if let Some(u) = web_url {
        c.env("PENDULAB_WEB_URL", u);
    }
    c.output().expect("the binary runs")
}

fn text(o: &[u8]) -> String {
    String::from_utf8_lossy(o).into_owned()
}

#[test]
fn a_shipped_preset_s_link_names_it_and_its_overrides_and_opens_them() {
    let o = pendulab(
        &[
            "link",
            "cart-pole-swing-up",
            "--set",
            "controller.tau_c=0.8",
            "--set",
            "plant.mc=1.25",
            "--base",
            "https://example.org/pendulab/",
            "--play",
            "--speed",
            "0.5",
            "--until",
            "3",
        ],
        None,
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let line = text(&o.stdout);
    let fragment = line
        .trim()
        .strip_prefix("https://example.org/pendulab/")
        .expect("the link starts with the base");
    // The issue's own form of a link.
    assert_eq!(
        fragment,
        "#preset=cart-pole-swing-up&set=controller.tau_c%3D0.8&set=plant.mc%3D1.25&play&speed=0.5&until=3"
    );
    let link = Link::parse(fragment).unwrap();
    let sets = ["controller.tau_c=0.8".to_string(), "plant.mc=1.25".into()];
    let want = Preset::load("cart-pole-swing-up", &sets).unwrap();
    assert_eq!(link.preset().unwrap().0, want);
}

#[test]
fn a_file_travels_whole_with_its_overrides_applied() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("mine.toml");
    std::fs::write(
        &file,
        "name = \"mine\"\n[initial]\ntheta = 0.1234567890123\n[controller]\ntau_c = 0.45\n",
    )
    .unwrap();
    let f = file.to_str().unwrap();
    let o = pendulab(
        &["link", f, "--set", "plant.m2=0.5"],
        Some("http://127.0.0.1:8000/"),
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let line = text(&o.stdout);
    let fragment = line.trim().strip_prefix("http://127.0.0.1:8000/").unwrap();
    assert!(fragment.starts_with("#toml="), "{fragment}");
    let opened = Link::parse(fragment).unwrap().preset().unwrap().0;
    let want = Preset::load(f, &["plant.m2=0.5".to_string()]).unwrap();
    assert_eq!(opened, want, "bit for bit, overrides applied");
}

#[test]
fn bad_input_is_refused_as_run_refuses_it() {
    // No address: the message says where one comes from.
    let o = pendulab(&["link", "ecp505-stabilize"], None);
    assert_eq!(o.status.code(), Some(2));
    let e = text(&o.stderr);
    assert!(
        e.contains("--base") && e.contains("PENDULAB_WEB_URL"),
        "{e}"
    );
    // The same refusal, word for word, as `run` gives for the same override.
    let bad = ["--set", "controller.tau_c=-1"];
    let l = pendulab(
        &[
            "link",
            "ecp505-stabilize",
            bad[0],
            bad[1],
            "--base",
            "http://x/",
        ],
        None,
    );
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let r = pendulab(
        &[
            "run",
            "ecp505-stabilize",
            bad[0],
            bad[1],
            "--out",
            out.to_str().unwrap(),
        ],
        None,
    );
    assert_eq!((l.status.code(), r.status.code()), (Some(2), Some(2)));
    assert_eq!(text(&l.stderr), text(&r.stderr));
    assert!(text(&l.stderr).contains("controller.tau_c"));
    for (args, says) in [
        (vec!["--base", "ftp://x/"], "http://"),
        (vec!["--base", "http://x/#a"], "without `#`"),
        (vec!["--base", "http://x/", "--speed", "100"], "speed=100"),
        (vec!["--base", "http://x/", "--until", "-1"], "until=-1"),
    ] {
        let mut a = vec!["link", "ecp505-stabilize"];
        a.extend(args.iter());
        let o = pendulab(&a, None);
        assert_eq!(o.status.code(), Some(2), "{a:?}");
        let e = text(&o.stderr);
        assert!(e.contains(says) && !e.contains("panicked"), "{a:?}: {e}");
    }
    let o = pendulab(&["link", "nope", "--base", "http://x/"], None);
    assert!(
        text(&o.stderr).contains("unknown preset"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn a_link_the_page_cannot_read_is_shortened_or_refused_and_the_address_is_checked() {
    let dir = tempfile::tempdir().unwrap();
    let long = dir.path().join("long.toml");
    std::fs::write(
        &long,
        format!(
            "name = \"long\"\ndescription = \"{}\"\n[initial]\ntheta = 0.2\n",
            "words ".repeat(100_000)
        ),
    )
    .unwrap();
    let o = pendulab(
        &["link", long.to_str().unwrap(), "--base", "http://x/"],
        None,
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let link = text(&o.stdout);
    assert!(
        link.len() < pendulab_lab::link::MAX_FRAGMENT,
        "{}",
        link.len()
    );
    assert!(
        text(&o.stderr).contains("description is left out"),
        "{}",
        text(&o.stderr)
    );
    let l = Link::parse(link.trim().trim_start_matches("http://x/")).unwrap();
    let (p, _) = l.preset().unwrap();
    assert_eq!(p.initial[2], 0.2, "the run's numbers travel");
    // 5000 disturbances: too large for any link.
    let mut many = String::from("name = \"many\"\n");
    for k in 0..5000 {
        many.push_str(&format!(
            "[[disturbance]]\nkind = \"impulse\"\nat = {}.5\nlength = 0.05\nmagnitude = 0.1\n",
            k
        ));
    }
    let file = dir.path().join("many.toml");
    std::fs::write(&file, many).unwrap();
    let o = pendulab(
        &["link", file.to_str().unwrap(), "--base", "http://x/"],
        None,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stdout).is_empty());
    let e = text(&o.stderr);
    assert!(
        e.contains("more than the web app reads") && e.lines().count() == 1,
        "{e}"
    );
    // The address: any case of the scheme, a host, no control characters.
    let ok = pendulab(
        &[
            "link",
            "ecp505-stabilize",
            "--base",
            "HTTPS://Example.org/p/",
        ],
        None,
    );
    assert!(ok.status.success(), "{}", text(&ok.stderr));
    for bad in ["https://", "https://x/\u{1b}[2J\u{7}", "ftp://x/", "x/"] {
        let o = pendulab(&["link", "ecp505-stabilize", "--base", bad], None);
        assert_eq!(o.status.code(), Some(2), "{bad:?}");
        let e = text(&o.stderr);
        assert!(!e.contains('\u{1b}') && e.contains("--base"), "{e:?}");
    }
}
