//! Steady-state control steps do not allocate (a counting global allocator in this test binary),
//! apart from one allocation per solve inside clarabel's timers.

// Test and bench code outside #[test] functions: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used, clippy::panic)]

mod common;

use common::Plant;
use rosi_pfc::{Layout, Pfc, PfcConfig, ProcessModel, QpConfig, QpController, Setpoint};
use std::alloc::{GlobalAlloc, Layout as MemoryLayout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator; only counts calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: MemoryLayout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: MemoryLayout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: MemoryLayout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn pfc_and_qp_steps_do_not_allocate_in_steady_state() {
    for layout in [Layout::Single, Layout::Paired] {
        let model = ProcessModel::rosi(layout);
        let config = PfcConfig {
            layout,
            rate_limit: Some(1.0),
            ..PfcConfig::default()
        };
        let sp = Setpoint::lift(0.6, 0.7);
        let mut pfc = Pfc::new(config.clone(), model.clone()).unwrap();
        let mut qp = QpController::new(config, QpConfig::default(), model.clone()).unwrap();
        let mut a = Plant::new(model.clone(), -0.5);
        let mut b = Plant::new(model.clone(), -0.5);
        let mut counted = [0; 2];
        for k in 0..60 {
            let (ma, mb) = (a.measure(), b.measure());
            let before = ALLOCATIONS.load(Ordering::Relaxed);
            let ca = pfc.step(&ma, &sp).unwrap();
            let middle = ALLOCATIONS.load(Ordering::Relaxed);
            let cb = qp.step(&mb, &sp).unwrap();
            let after = ALLOCATIONS.load(Ordering::Relaxed);
            assert!(cb.outcome.solved());
            if k >= 10 {
                counted[0] += middle - before;
                counted[1] += after - middle;
            }
            a.apply(&ca);
            b.apply(&cb.command);
        }
        println!(
            "{layout:?}: allocations in 50 steps: PFC {}, QP {}",
            counted[0], counted[1]
        );
        assert_eq!(counted[0], 0, "{layout:?}: the PFC step allocated");
        // clarabel 0.11 itself allocates once per solve: `solve()` resets its internal timers,
        // which drops a nested HashMap that the next `start_subtimer` re-creates (404 bytes).
        // Everything this crate does per step is allocation-free.
        assert!(
            counted[1] <= 50,
            "{layout:?}: {} allocations in 50 QP steps",
            counted[1]
        );
    }
}
