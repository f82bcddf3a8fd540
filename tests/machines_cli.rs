//! Every machine of the catalogue end to end through the command line: `run` with its
//! own columns, `screenshot`, and all five studies of `analyze`.

mod common;

use common::*;
use pendulab_core::machine::MACHINES;

use std::process::Output;

fn ok(o: &Output, what: &str) {
    assert!(
        o.status.success(),
        "{what}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn run_writes_each_machines_own_columns_and_summary() {
    let dir = tempfile::tempdir().unwrap();
    for m in MACHINES {
        let out = format!("run-{}", m.id);
        ok(
            &pendulab_in(
                &["run", m.default_preset, "--duration", "2", "--out", &out],
                dir.path(),
            ),
            m.id,
        );
        let traj = std::fs::read_to_string(dir.path().join(&out).join("trajectory.csv")).unwrap();
        let header = traj.lines().next().unwrap();
        let mut want = vec!["t".to_string()];
        want.extend(m.state_names());
        want.push(m.input.name.to_string());
        want.push(format!("{}_ref", m.actuated().name));
        want.push(m.push_column.to_string());
        assert_eq!(header, want.join(","), "{}", m.id);
        let cols = header.split(',').count();
        assert!(
            traj.lines().skip(1).all(|l| l.split(',').count() == cols),
            "{}",
            m.id
        );
        let section = std::fs::read_to_string(dir.path().join(&out).join("section.csv")).unwrap();
        let np = pendulab_core::preset::Preset::load(m.default_preset, &[])
            .unwrap()
            .controller
            .n_params;
        let ps: Vec<String> = (1..=np).map(|i| format!("p{i}")).collect();
        assert!(
            section.starts_with(&format!(
                "k,t,{},{},cost",
                m.state_names().join(","),
                ps.join(",")
            )),
            "{}: {}",
            m.id,
            section.lines().next().unwrap()
        );
        let s: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join(&out).join("summary.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(s["machine"], m.id);
        assert_eq!(s["final_state"].as_array().unwrap().len(), 2 * m.dof());
        for key in [
            format!("max_abs_{}", m.actuated().name),
            format!("max_abs_{}", m.input.name),
        ] {
            assert!(s[&key].as_f64().unwrap() > 0.0, "{}: {key}", m.id);
        }
        for c in m.unactuated() {
            assert!(s[format!("max_abs_{}", c.name)].is_number(), "{}", m.id);
        }
    }
}

#[test]
fn screenshot_renders_each_machine() {
    let dir = tempfile::tempdir().unwrap();
    for m in MACHINES {
        let png = format!("{}.png", m.id);
        ok(
            &pendulab_in(
                &[
                    "screenshot",
                    m.default_preset,
                    "--time",
                    "0.3",
                    "--size",
                    "640x400",
                    "--out",
                    &png,
                ],
                dir.path(),
            ),
            m.id,
        );
        let img = image::open(dir.path().join(&png)).unwrap().to_rgba8();
        assert_eq!(img.dimensions(), (640, 400));
        let distinct: std::collections::HashSet<_> = img.pixels().map(|p| p.0).collect();
        assert!(distinct.len() > 50, "{}: the window has content", m.id);
    }
}

#[test]
fn the_five_studies_run_on_each_machine() {
    let dir = tempfile::tempdir().unwrap();
    for m in MACHINES {
        let studies: [&[&str]; 5] = [
            &[
                "contraction",
                "--radii",
                "2",
                "--angles",
                "4",
                "--k0",
                "1",
                "--r-max",
                "1e-4",
            ],
            &["return-map"],
            &[
                "basin",
                "--n",
                "3",
                "--decisions",
                "3",
                "--theta-max",
                "0.02",
                "--theta-dot-max",
                "0.02",
            ],
            &["robustness", "--n", "2", "--span", "5"],
            &[
                "disturbance",
                "--magnitudes",
                "2",
                "--phases",
                "1",
                "--max-magnitude",
                "0.01",
            ],
        ];
        for study in studies {
            let out = format!("{}-{}", m.id, study[0]);
            let mut args = vec![
                "analyze",
                study[0],
                m.default_preset,
                "--set",
                "simulation.duration=3",
                "--out",
                &out,
            ];
            args.extend_from_slice(&study[1..]);
            ok(
                &pendulab_in(&args, dir.path()),
                &format!("{} {}", m.id, study[0]),
            );
            let d = dir.path().join(&out);
            let s: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap())
                    .unwrap();
            assert_eq!(s["machine"], m.id);
            let csv = std::fs::read_to_string(d.join("results.csv")).unwrap();
            assert!(csv.lines().count() >= 2, "{} {}", m.id, study[0]);
            if study[0] == "robustness" {
                let header = csv.lines().next().unwrap();
                assert!(
                    header.contains(&format!("{} error", m.robustness_axes[0])),
                    "{header}"
                );
                assert!(
                    header.contains(&format!("max_abs_{}", m.input.name)),
                    "{header}"
                );
            }
            if study[0] == "basin" {
                assert!(csv
                    .lines()
                    .next()
                    .unwrap()
                    .contains(&format!("{}0", m.unactuated()[0].name)));
            }
            assert!(d.join("plot.png").is_file());
        }
    }
}
