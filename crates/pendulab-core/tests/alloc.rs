//! The hot paths allocate nothing on any machine: prediction, decision, input, plant
//! step, and a whole closed-loop run into preallocated records.

use pendulab_core::control::Target;
use pendulab_core::integrate::rk4_step;
use pendulab_core::machine::MACHINES;
use pendulab_core::model::Vec3;
use pendulab_core::preset::{CatchKind, ControllerKind, Preset};
use pendulab_core::simulation::Records;
use pendulab_core::Controller;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    // Only the measuring thread counts: the test harness's own threads may allocate at
    // any time. A const-initialised Cell needs no allocation to reach.
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_in(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCATIONS.load(Ordering::SeqCst) - before
}

#[test]
fn hot_paths_do_not_allocate_on_any_machine() {
    for machine in MACHINES {
        let id = machine.id;
        let mut x = pendulab_core::State::zeros();
        x[1] = 0.02;
        x[2] = 0.05;
        x[3] = -0.1;
        let target = Target::origin(machine.n_eta());
        for np in 1..=4 {
            for zoh in [false, true] {
                let mut preset = Preset::nominal(machine);
                preset.controller.n_params = np;
                preset.controller.zoh_compensation = zoh;
                let Controller::Nmpc(mut ctl) = preset.build_controller() else {
                    unreachable!()
                };
                let n = allocations_in(|| {
                    std::hint::black_box(ctl.predict(&x, &target, &[0.01, 0.0, 0.0, 0.0][..np]));
                });
                assert_eq!(n, 0, "{id}: prediction np = {np}");
                let n = allocations_in(|| {
                    std::hint::black_box(ctl.decide(&x, 0.0));
                    std::hint::black_box(ctl.input(&x, 0.1));
                });
                assert_eq!(n, 0, "{id}: decision np = {np}, zoh {zoh}");
            }
        }

        let mut preset = Preset::nominal(machine);
        preset.initial = x;
        preset
            .disturbances
            .push(pendulab_core::disturbance::Disturbance {
                kind: pendulab_core::disturbance::DisturbanceKind::SensorNoise,
                at: 0.0,
                length: 0.0,
                magnitude: 1e-5,
                std: None,
            });
        let plant = preset.plant_model();
        let n = allocations_in(|| {
            std::hint::black_box(rk4_step(&x, 1e-3, |y| {
                plant.derivative(y, 0.01, &Vec3::zeros())
            }));
        });
        assert_eq!(n, 0, "{id}: plant step");

        preset.simulation.duration = 3.0;
        let mut sim = preset.build();
        let mut records = Records::with_capacity(20_000, 100);
        let n = allocations_in(|| sim.run_to_end(&mut records, |_| true));
        assert_eq!(
            n, 0,
            "{id}: a whole closed-loop run into preallocated records"
        );
        assert!(!records.trajectory.is_empty());

        // The classic controllers' runs allocate nothing either.
        let mut kinds = vec![ControllerKind::Lqr];
        if machine.can_swing_up() {
            kinds.push(ControllerKind::SwingUp);
        }
        for kind in kinds {
            let mut p = preset.clone();
            p.controller.kind = kind;
            p.controller.catch = CatchKind::Nmpc;
            if kind == ControllerKind::SwingUp {
                p.initial[2] = std::f64::consts::PI;
            }
            p.validate().unwrap();
            let mut sim = p.build();
            records.clear();
            let n = allocations_in(|| sim.run_to_end(&mut records, |_| true));
            assert_eq!(n, 0, "{id}: a whole {kind:?} run into preallocated records");
        }

        // Sensors (sampled, late, noisy, quantised), a lagging late actuator, and every
        // estimator: the run allocates nothing once built.
        let names = machine.state_names();
        for kind in ["exact", "difference", "kalman", "ekf"] {
            let mut set = vec![
                "sensors.rate=0.002".to_string(),
                "sensors.delay=0.003".to_string(),
                "actuator.lag=0.01".to_string(),
                "actuator.delay=0.002".to_string(),
                "actuator.resolution=0.001".to_string(),
                format!("estimator.kind=\"{kind}\""),
            ];
            for j in 0..machine.dof() {
                set.push(format!("sensors.{}.noise=1e-4", names[2 * j]));
                set.push(format!("sensors.{}.resolution=1e-4", names[2 * j]));
            }
            let p = Preset::from_toml(&preset.to_toml(), id, &set).unwrap();
            let mut sim = p.build();
            records.clear();
            records.seen.reserve(20_000);
            let n = allocations_in(|| sim.run_to_end(&mut records, |_| true));
            assert_eq!(
                n, 0,
                "{id}: a whole run with sensors and the {kind} estimator"
            );
            assert_eq!(records.seen.len(), records.trajectory.len());
            assert!(
                sim.estimation().is_some_and(|e| e.count > 100),
                "{id} {kind}"
            );
        }
    }
}
