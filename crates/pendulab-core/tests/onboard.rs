//! The controller's side of the loop as a board runs it ([`Onboard`], built from the
//! settings a board is sent, its messages through the link's frames) gives a run the
//! same bits as the simulation's own controller, on every shipped preset a board can run.

use pendulab_core::link::{encode_into, Decoder};
use pendulab_core::onboard::{Act, FromBoard, Onboard, Reading, ToBoard};
use pendulab_core::preset::shipped;
use pendulab_core::simulation::{Records, RemoteControl, RemoteFailed};
use pendulab_core::Preset;

/// A board in this process: every message framed, decoded and answered.
struct Loopback {
    onboard: Onboard,
    decoder: Decoder,
}

fn through_the_link<T: serde::Serialize + serde::de::DeserializeOwned>(
    decoder: &mut Decoder,
    message: &T,
) -> T {
    let mut bytes = Vec::new();
    encode_into(&postcard::to_allocvec(message).unwrap(), &mut bytes).unwrap();
    let mut out = None;
    for &b in &bytes {
        if let Some(n) = decoder.push(b).unwrap() {
            out = Some(postcard::from_bytes(&decoder.payload()[..n]).unwrap());
        }
    }
    out.expect("a whole frame")
}

impl RemoteControl for Loopback {
    fn step(&mut self, reading: &Reading) -> Result<Act, RemoteFailed> {
        let ToBoard::Step(r) = through_the_link(&mut self.decoder, &ToBoard::Step(*reading)) else {
            panic!("a step")
        };
        let (act, _) = self.onboard.step(&r, &mut || 0);
        let answer = FromBoard::Act {
            act,
            instructions: 0,
            decision_instructions: 0,
        };
        match through_the_link(&mut self.decoder, &answer) {
            FromBoard::Act { act, .. } => Ok(act),
            _ => panic!("an act"),
        }
    }
}

fn run(preset: &Preset, remote: bool) -> Records {
    let mut sim = preset.build();
    if remote {
        let mut decoder = Decoder::new();
        let ToBoard::Settings(settings) =
            through_the_link(&mut decoder, &ToBoard::Settings(preset.onboard_settings()))
        else {
            panic!("settings")
        };
        sim.set_remote(Box::new(Loopback {
            onboard: settings.build().unwrap(),
            decoder,
        }));
    }
    let mut rec = Records::default();
    sim.run_to_end(&mut rec, |_| true);
    rec
}

#[test]
fn every_shipped_preset_runs_the_same_bits_through_the_onboard_side() {
    let mut checked = 0;
    for p in shipped::SHIPPED {
        let name = p.name;
        let mut preset = Preset::load(name, &[]).unwrap();
        if preset
            .disturbances
            .iter()
            .any(|d| d.kind == pendulab_core::disturbance::DisturbanceKind::SensorNoise)
        {
            continue;
        }
        preset.simulation.duration = preset.simulation.duration.min(4.0);
        let local = run(&preset, false);
        let board = run(&preset, true);
        assert_eq!(local.trajectory.len(), board.trajectory.len(), "{name}");
        for (a, b) in local.trajectory.iter().zip(&board.trajectory) {
            let same = a.t.to_bits() == b.t.to_bits()
                && a.input.to_bits() == b.input.to_bits()
                && a.reference.to_bits() == b.reference.to_bits()
                && a.state
                    .iter()
                    .zip(b.state.iter())
                    .all(|(x, y)| x.to_bits() == y.to_bits());
            assert!(same, "{name} at t = {}: {a:?} vs {b:?}", a.t);
        }
        assert_eq!(local.section.len(), board.section.len(), "{name}");
        for (a, b) in local.section.iter().zip(&board.section) {
            let (da, db) = (
                a.decision.map(|d| (d.p, d.iterations)),
                b.decision.map(|d| (d.p, d.iterations)),
            );
            assert_eq!(da, db, "{name}, decision {}", a.k);
        }
        checked += 1;
    }
    assert!(checked >= 20, "only {checked} presets checked");
}
