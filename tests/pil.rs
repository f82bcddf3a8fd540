//! `pendulab pil`: the controller on the Cortex-M4 of QEMU's `mps2-an386` decides as the
//! desktop does, bit for bit, and a board that stops answering ends the run with a
//! clear message within the bounded wait, files whole.
//!
//! Needs `qemu-system-arm` and the `thumbv7em-none-eabihf` standard library (`.ci/run`
//! installs both); the firmware is built with `firmware/build.sh` when it is missing.

mod common;

use common::{bin, firmware_binary, json, stabilize_presets, stderr};
use pendulab_core::control::BOARD_TARGETS;
use pendulab_core::family::Basis;
use pendulab_core::link::{encode_into, Decoder};
use pendulab_core::onboard::{FromBoard, Onboard, ToBoard};
use pendulab_core::preset::shipped::SHIPPED;
use std::io::{Read, Write};
use std::os::unix::io::FromRawFd;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// The firmware for `board`, built with `firmware/build.sh` if it is not there yet.
fn firmware(board: &str) -> PathBuf {
    firmware_binary(board, "pendulab-firmware")
}

/// The presets run on the board: every shipped preset (each machine's stabilising one,
/// the swing-ups, the sensors with their estimators, the limit cycle, model error,
/// disturbances, the plant on its own) but the one whose 22 targets do not fit its
/// settings' capacity (see `a_controller_too_big_for_the_board_is_reported_...`).
fn presets() -> Vec<&'static str> {
    let v: Vec<&str> = SHIPPED
        .iter()
        .map(|p| p.name)
        .filter(|&n| n != TOO_BIG)
        .collect();
    for m in stabilize_presets() {
        assert!(v.contains(&m), "{m} is not shipped");
    }
    v
}

/// The shipped preset too big for the board.
const TOO_BIG: &str = "reaction-wheel-speed";

#[test]
fn the_board_gives_the_desktops_trajectory_bit_for_bit() {
    for_each_preset("mps2-an386", &presets());
}

#[test]
fn a_cortex_m7_with_a_double_precision_fpu_gives_the_same_bits_in_fewer_instructions() {
    // The same presets on both boards: the same files, and hardware f64 costs far less.
    let names = ["ecp505-stabilize", "reaction-wheel-imu"];
    let m4 = for_each_preset("mps2-an386", &names);
    let m7 = for_each_preset("mps2-an500", &names);
    for ((a, sa), (b, sb)) in m4.iter().zip(&m7) {
        assert!(a == b, "the boards' trajectories differ");
        assert!(sb * 3 < *sa, "M7 {sb} vs M4 {sa} instructions per step");
    }
}

/// Runs each preset with `run` and on `board` and checks them; gives the board's
/// `trajectory.csv` and median instructions per step.
fn for_each_preset(board: &str, names: &[&str]) -> Vec<(Vec<u8>, u64)> {
    let elf = firmware(board);
    let dir = tempfile::tempdir().unwrap();
    let mut kept = Vec::new();
    for &name in names {
        let run = dir.path().join(format!("{name}-run"));
        let pil = dir.path().join(format!("{name}-pil"));
        let common = ["--duration", "3", "--no-timing", "--out"];
        let o = bin()
            .args(["run", name])
            .args(common)
            .arg(&run)
            .output()
            .unwrap();
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let start = Instant::now();
        let o = bin()
            .args(["pil", name])
            .args(common)
            .arg(&pil)
            .arg("--firmware")
            .arg(&elf)
            .args(["--board", board])
            .output()
            .unwrap();
        let wall = start.elapsed();
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        for file in ["trajectory.csv", "section.csv"] {
            let a = std::fs::read(run.join(file)).unwrap();
            let b = std::fs::read(pil.join(file)).unwrap();
            assert!(a == b, "{name}: {file} differs between run and pil");
        }
        let s = json(&pil.join("summary.json"));
        let r = json(&run.join("summary.json"));
        assert_eq!(s["status"], r["status"], "{name}");
        assert_eq!(s["final_state"], r["final_state"], "{name}");
        let mcu = &s["mcu"];
        assert_eq!(mcu["board"], board, "{name}");
        let n = |k: &str, f: &str| mcu[k][f].as_u64().unwrap();
        let (step, step_max) = (
            n("instructions_per_step", "median"),
            n("instructions_per_step", "max"),
        );
        // A controller's step costs more than 500 instructions (the M7's ECP 505 step is
        // 1,120); without one, a step is the board's bookkeeping of the link.
        let floor = if s["controller"] == "none" { 100 } else { 500 };
        assert!(step > floor && step <= step_max, "{name}: {mcu}");
        // The shares it prints: the counts over dt and tau_c as the preset gives them, at
        // the summary's reference clock.
        let err = stderr(&o);
        let hz = mcu["reference_hz"].as_f64().unwrap();
        let preset = pendulab_core::Preset::load(name, &[]).unwrap();
        let share = |count: u64, period: f64| 100.0 * count as f64 / (period * hz);
        let dt = preset.simulation.dt;
        let line = format!(
            "per plant step: {step} instructions (median), {:.1} % of dt",
            share(step, dt)
        );
        assert!(err.contains(&line), "{name}: {line:?} not in {err}");
        // The slowest step less its decision: the tracking's worst case (a converged state
        // is cheaper: libm's sine returns tiny angles as they are), below the step that
        // decides.
        let besides = n("instructions_per_step", "max_besides_decision");
        assert!(step <= besides && besides <= step_max, "{name}: {mcu}");
        let line = format!(
            "the most a plant step took besides its decision: {besides} instructions, {:.1} % of dt",
            share(besides, dt)
        );
        assert!(err.contains(&line), "{name}: {line:?} not in {err}");
        let decisions = s["decisions"].as_u64().unwrap();
        if decisions > 0 {
            let dec = n("instructions_per_decision", "median");
            let dec_max = n("instructions_per_decision", "max");
            // A decision integrates `prediction_steps` RK4 steps per prediction, several
            // times: more than a plant step's work (its tracking, and an estimator's).
            assert!(dec > step && dec <= step_max, "{name}: {mcu}");
            let tau_c = preset.controller.tau_c;
            let line = format!(
                "per decision: {dec} instructions (median) and {dec_max} (max), {:.1} % and {:.1} % of tau_c",
                share(dec, tau_c),
                share(dec_max, tau_c)
            );
            assert!(err.contains(&line), "{name}: {line:?} not in {err}");
        } else {
            assert!(!err.contains("per decision"), "{name}: {err}");
        }
        let b = |k: &str| mcu[k].as_u64().unwrap();
        assert!(
            b("flash_bytes") > 50_000 && b("flash_bytes") <= 256 * 1024,
            "{name}: {mcu}"
        );
        assert!(
            b("stack_bytes") > 1_000 && b("ram_bytes") <= 64 * 1024,
            "{name}: {mcu}"
        );
        assert!(
            b("ram_bytes") > b("stack_bytes") + b("region_bytes"),
            "{name}: {mcu}"
        );
        // The region holds each target's linearisation and, where room is left, the
        // prediction's table of the family's basis (one target has it; the limit cycle's
        // two leave no room, and its decisions compute it, with the same bits).
        if let Some(config) = preset.onboard_settings().controller.nmpc_config() {
            let linear = config.linearisation_bytes() as u64;
            let table = ((2 * config.prediction_steps + 1) * size_of::<Basis>()) as u64;
            let region = b("region_bytes");
            match name {
                "ecp505-stabilize" => assert!(region >= linear + table, "{name}: {mcu}"),
                "ecp505-limit-cycle" => {
                    assert!(region >= linear && region < linear + table, "{name}: {mcu}")
                }
                _ => assert!(region >= linear, "{name}: {mcu}"),
            }
        }
        eprintln!("{name} on {board}: {step} instructions per step, {wall:.1?} wall");
        kept.push((std::fs::read(pil.join("trajectory.csv")).unwrap(), step));
    }
    kept
}

/// A pseudo-terminal pair: (the board's end, the path of the desktop's end).
fn pty() -> (std::fs::File, PathBuf) {
    let (mut master, mut slave) = (0, 0);
    // SAFETY: openpty fills two descriptors this test then owns.
    let r = unsafe {
        libc::openpty(
            &mut master,
            &mut slave,
            std::ptr::null_mut(),
            std::ptr::null(),
            std::ptr::null(),
        )
    };
    assert_eq!(r, 0, "openpty");
    let path = std::fs::read_link(format!("/proc/self/fd/{slave}")).unwrap();
    // SAFETY: the master descriptor is ours; the slave is reopened by path by the child.
    let board = unsafe { std::fs::File::from_raw_fd(master) };
    // SAFETY: as above; keeping it open keeps the pair alive until the child opens it.
    let _keep = unsafe { std::fs::File::from_raw_fd(slave) };
    std::mem::forget(_keep);
    (board, path)
}

/// The next message the desktop sent.
fn read_message(port: &mut std::fs::File, decoder: &mut Decoder) -> ToBoard {
    let mut b = [0u8; 1];
    loop {
        port.read_exact(&mut b).unwrap();
        if let Some(n) = decoder.push(b[0]).unwrap() {
            return postcard::from_bytes(&decoder.payload()[..n]).unwrap();
        }
    }
}

fn write_message(port: &mut std::fs::File, m: &FromBoard) {
    let mut out = Vec::new();
    encode_into(&postcard::to_allocvec(m).unwrap(), &mut out).unwrap();
    port.write_all(&out).unwrap();
}

#[test]
fn a_board_that_stops_answering_ends_the_run_within_the_wait_files_whole() {
    let (mut port, path) = pty();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let mut child = bin()
        .args([
            "pil",
            "ecp505-stabilize",
            "--no-timing",
            "--wait",
            "1",
            "--port",
        ])
        .arg(&path)
        .arg("--out")
        .arg(&out)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Play the board over the pty for 250 steps, then fall silent.
    let mut decoder = Decoder::new();
    let mut board: Option<Onboard> = None;
    let answered = 250;
    let mut steps = 0;
    let silent_at;
    loop {
        match read_message(&mut port, &mut decoder) {
            ToBoard::Hello => write_message(
                &mut port,
                &FromBoard::Hello {
                    board: "a test's board".into(),
                    version: pendulab_core::onboard::VERSION,
                },
            ),
            ToBoard::Settings(s) => {
                board = Some(s.build().unwrap());
                write_message(&mut port, &FromBoard::Ready);
            }
            ToBoard::Step(r) => {
                if steps == answered {
                    silent_at = Instant::now();
                    break;
                }
                let (act, _) = board.as_mut().unwrap().step(&r, &mut || 0);
                write_message(
                    &mut port,
                    &FromBoard::Act {
                        act,
                        instructions: 1,
                        decision_instructions: 0,
                    },
                );
                steps += 1;
            }
            ToBoard::Finish => panic!("the run cannot have ended"),
        }
    }
    let status = child.wait().unwrap();
    let waited = silent_at.elapsed();
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert_eq!(status.code(), Some(1), "{err}");
    assert!(
        err.contains("did not answer a step within 1.0 s") && err.contains("t = 0.250 s"),
        "{err}"
    );
    assert!(waited < Duration::from_secs(5), "waited {waited:?}");
    // Whole files: every step the board answered, and a summary that says why it ended.
    let trajectory = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    assert_eq!(
        trajectory.lines().count(),
        1 + answered,
        "{trajectory:.200}"
    );
    let s = json(&out.join("summary.json"));
    assert_eq!(s["status"], "diverged");
    assert_eq!(s["reason"], "the link to the controller's board failed");
    assert!(
        s["mcu"]["flash_bytes"].is_null(),
        "no memory figures from a silent board"
    );
}

/// The pids of QEMUs whose command line mentions `needle`.
fn qemus_with(needle: &str) -> Vec<i32> {
    let mut v = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<i32>() else {
            continue;
        };
        let cmd = std::fs::read(format!("/proc/{pid}/cmdline")).unwrap_or_default();
        let cmd = String::from_utf8_lossy(&cmd);
        if cmd.contains("qemu-system-arm") && cmd.contains(needle) {
            v.push(pid);
        }
    }
    v
}

/// The QEMU a run with `needle` in its folder's name started, once it has (30 s at most).
fn started_qemu(needle: &str) -> i32 {
    let deadline = Instant::now() + Duration::from_secs(30);
    loop {
        if let Some(&p) = qemus_with(needle).first() {
            return p;
        }
        assert!(Instant::now() < deadline, "QEMU did not start");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn a_stopped_qemu_ends_the_run_within_the_wait_and_is_stopped() {
    let elf = firmware("mps2-an386");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let child = bin()
        .args([
            "pil",
            "ecp505-stabilize",
            "--duration",
            "60",
            "--wait",
            "2",
            "--out",
        ])
        .arg(&out)
        .arg("--firmware")
        .arg(&elf)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let needle = format!("pendulab-pil-{}-", child.id());
    // Wait for its QEMU, let it run a moment, then freeze it.
    let pid = started_qemu(&needle);
    std::thread::sleep(Duration::from_millis(1500));
    // SAFETY: a signal to a process this test's child started.
    unsafe { libc::kill(pid, libc::SIGSTOP) };
    let frozen = Instant::now();
    let o = child.wait_with_output().unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("did not answer a step within 2.0 s"), "{err}");
    assert!(
        frozen.elapsed() < Duration::from_secs(8),
        "{:?}",
        frozen.elapsed()
    );
    assert!(qemus_with(&needle).is_empty(), "QEMU was left running");
    let s = json(&out.join("summary.json"));
    assert_eq!(s["status"], "diverged");
    let t = s["final_time"].as_f64().unwrap();
    let rows = std::fs::read_to_string(out.join("trajectory.csv"))
        .unwrap()
        .lines()
        .count();
    assert!(t > 0.0 && t < 60.0 && rows > 1, "t = {t}, {rows} rows");
}

#[test]
fn an_interrupted_run_stops_its_qemu_and_leaves_nothing() {
    // SIGINT (Ctrl+C) and SIGTERM end `pil` as they end every command, and its QEMU and
    // QEMU's folder go with it: the handler exits without running destructors.
    let elf = firmware("mps2-an386");
    let dir = tempfile::tempdir().unwrap();
    for signal in [libc::SIGINT, libc::SIGTERM] {
        let out = dir.path().join(format!("out-{signal}"));
        let child = bin()
            .args(["pil", "ecp505-stabilize", "--duration", "60", "--out"])
            .arg(&out)
            .arg("--firmware")
            .arg(&elf)
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let needle = format!("pendulab-pil-{}-", child.id());
        started_qemu(&needle);
        std::thread::sleep(Duration::from_millis(500));
        // SAFETY: a signal to this test's own child.
        unsafe { libc::kill(child.id() as libc::pid_t, signal) };
        let o = child.wait_with_output().unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(130), "{err}");
        assert!(err.contains("interrupted"), "{err}");
        // Killed, QEMU is reaped by init: give it a moment to leave the process table.
        let deadline = Instant::now() + Duration::from_secs(5);
        while !qemus_with(&needle).is_empty() {
            assert!(Instant::now() < deadline, "QEMU was left running");
            std::thread::sleep(Duration::from_millis(20));
        }
        let left: Vec<_> = std::fs::read_dir(std::env::temp_dir())
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().starts_with(&needle))
            .collect();
        assert!(left.is_empty(), "QEMU's folder was left: {left:?}");
        assert!(!out.exists(), "{}", out.display());
    }
}

#[test]
fn refusals_name_the_flag_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let cases: [(&[&str], &str); 4] = [
        (
            &["--board", "mps2-an999"],
            "--board mps2-an999: one of mps2-an386, mps2-an500",
        ),
        (
            &["--firmware", "/no/such/elf"],
            "--firmware /no/such/elf: no such file; build it with firmware/build.sh mps2-an386",
        ),
        (&["--wait", "0"], "--wait"),
        (&["--port", "/no/such/port"], "--port /no/such/port"),
    ];
    for (args, says) in cases {
        let o = bin()
            .args(["pil", "ecp505-stabilize", "--out"])
            .arg(&out)
            .args(args)
            .output()
            .unwrap();
        let err = stderr(&o);
        assert!(!o.status.success() && err.contains(says), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
    // A sensor-noise disturbance is drawn between the estimator and the controller.
    let noisy = dir.path().join("noisy.toml");
    let text = pendulab_core::preset::shipped::shipped("ecp505-stabilize")
        .unwrap()
        .text;
    std::fs::write(
        &noisy,
        format!("{text}\n[[disturbance]]\nkind = \"sensor_noise\"\nmagnitude = 0.001\n"),
    )
    .unwrap();
    let o = bin()
        .arg("pil")
        .arg(&noisy)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = stderr(&o);
    assert!(
        !o.status.success() && err.contains("sensors.<quantity>.noise"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn a_controller_too_big_for_the_board_is_reported_with_what_its_size_comes_from() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let elf = firmware("mps2-an386");
    let pil = |set: &[&str]| {
        let mut c = bin();
        c.args(["pil", TOO_BIG, "--duration", "0.6", "--out"])
            .arg(&out)
            .arg("--firmware")
            .arg(&elf);
        for s in set {
            c.args(["--set", s]);
        }
        c.output().unwrap()
    };
    // Twenty-two targets pass the board's capacity for its settings: the desktop says so
    // before it starts a board.
    let o = pil(&[]);
    let err = stderr(&o);
    assert!(!o.status.success(), "{err}");
    let targets = shipped_targets(TOO_BIG);
    assert!(
        err.contains(&format!(
            "controller.targets: {targets} targets; a board takes at most {BOARD_TARGETS}"
        )),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(!out.join("trajectory.csv").exists(), "{err}");
    // Six targets fit the settings but not the region: six linearisations (41 nodes each)
    // take 65 KB of its 32 KiB. The board says so, and the desktop adds the fields the
    // size comes from, with its sum.
    let target = |v: f64| format!("{{xi_f = [0.0, {v:.1}], eta_f = [0.0, 0.0]}}");
    let six: Vec<String> = [0.0, 30.0, 60.0, 90.0, 60.0, 30.0].map(target).into();
    let o = pil(&[&format!("controller.targets=[{}]", six.join(", "))]);
    let err = stderr(&o);
    assert!(!o.status.success(), "{err}");
    let says = format!(
        "6 targets (controller.targets) x 41 nodes (controller.prediction_steps + 1) x 264 bytes = {} bytes",
        6 * 41 * 264
    );
    assert!(
        err.contains("the controller's memory is full") && err.contains(&says),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(!out.join("trajectory.csv").exists(), "{err}");
    // Two targets fit, and run.
    let two = format!("controller.targets=[{}, {}]", target(30.0), target(0.0));
    let o = pil(&[&two]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn the_firmware_has_no_allocator() {
    // Its symbols are there (the store's placement among them), and none of an
    // allocator or of the `alloc` crate: nothing on the board can allocate.
    for board in ["mps2-an386", "mps2-an500"] {
        let elf = std::fs::read(firmware(board)).unwrap();
        let has = |s: &str| elf.windows(s.len()).any(|w| w == s.as_bytes());
        assert!(
            has("pendulab_core5store3imp5place"),
            "{board}: no symbols to read"
        );
        for name in ["__rust_alloc", "__rg_alloc", "__rdl_alloc", "_ZN5alloc"] {
            assert!(!has(name), "{board}: the firmware links {name}");
        }
    }
}

/// How many targets a shipped preset has.
fn shipped_targets(name: &str) -> usize {
    let text = pendulab_core::preset::shipped::shipped(name).unwrap().text;
    let v: toml::Value = toml::from_str(text).unwrap();
    v["controller"]["targets"].as_array().unwrap().len()
}
