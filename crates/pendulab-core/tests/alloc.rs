//! The hot paths allocate nothing: prediction, optimisation, plant step, simulation step.

use pendulab_core::control::Target;
use pendulab_core::integrate::rk4_step;
use pendulab_core::model::{State, UnderactuatedSystem, Vec2};
use pendulab_core::preset::Preset;
use pendulab_core::simulation::Records;
use pendulab_core::Controller;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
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
    f();
    ALLOCATIONS.load(Ordering::SeqCst) - before
}

// One test function so no other test thread allocates while counting.
#[test]
fn hot_paths_do_not_allocate() {
    for np in 1..=3 {
        let preset =
            Preset::load("ecp505-stabilize", &[format!("controller.n_params={np}")]).unwrap();
        let Controller::Nmpc(mut ctl) = preset.build_controller() else {
            unreachable!()
        };
        let x = State::new(0.01, 0.0, 0.2, 0.3);
        let n = allocations_in(|| {
            std::hint::black_box(ctl.predict(&x, &Target::ORIGIN, &[0.01, 0.0, 0.0][..np]));
        });
        assert_eq!(n, 0, "prediction np = {np}");
        let n = allocations_in(|| {
            std::hint::black_box(ctl.decide(&x, 0.0));
            std::hint::black_box(ctl.force(&x, 0.1));
        });
        assert_eq!(n, 0, "decision np = {np}");
    }

    let preset = Preset::load("ecp505-disturbance", &[]).unwrap();
    let plant = preset.plant_model();
    let x = State::new(0.01, 0.0, 0.2, 0.3);
    let n = allocations_in(|| {
        std::hint::black_box(rk4_step(&x, 1e-3, |y| {
            plant.state_derivative(y, 0.5, &Vec2::zeros())
        }));
    });
    assert_eq!(n, 0, "plant step");

    let mut sim = preset.build();
    let mut records = Records::with_capacity(20_000, 100);
    let n = allocations_in(|| sim.run_to_end(&mut records, |_| {}));
    assert_eq!(n, 0, "a whole closed-loop run into preallocated records");
    assert_eq!(records.trajectory.len(), 12_000);
}
