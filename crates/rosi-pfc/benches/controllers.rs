//! One PFC step (3 basis functions, 10 coincidence points, 3 s horizon; target median <= 2 us)
//! and one QP step with N = 40 (target median <= 300 us), mid-manoeuvre on the kinematic model.
//!
//! Each is measured twice: wall time (criterion's default) and the CPU time of the benchmark
//! thread (`*_cpu`, `CLOCK_THREAD_CPUTIME_ID`), which excludes time the thread is descheduled on
//! a loaded machine.

// Test and bench code outside #[test] functions: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used, clippy::panic)]

use criterion::{Criterion, criterion_group, criterion_main};
use rosi_kinematics::FlipperAngles;
use rosi_pfc::{Layout, Pfc, PfcConfig, ProcessModel, QpConfig, QpController, Setpoint};
use std::hint::black_box;
use std::time::Duration;

/// CPU time consumed by the calling thread.
fn thread_cpu_time() -> Duration {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime only writes the timespec it is given, which is valid and owned.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID) failed");
    Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32)
}

/// Benchmarks `step` under wall time as `name` and under thread CPU time as `name_cpu`.
fn bench_both<O>(c: &mut Criterion, name: &str, mut step: impl FnMut() -> O) {
    c.bench_function(name, |b| b.iter(&mut step));
    c.bench_function(&format!("{name}_cpu"), |b| {
        b.iter_custom(|iters| {
            let start = thread_cpu_time();
            for _ in 0..iters {
                black_box(step());
            }
            thread_cpu_time() - start
        })
    });
}

/// Measurements of a flipper sweep toward the set-point, so each step sees new data.
fn samples(model: &ProcessModel) -> Vec<rosi_pfc::Measurement> {
    (0..64)
        .map(|k| {
            let t = -0.6 + 0.01 * k as f64;
            model
                .measure(&FlipperAngles::new(t, t + 0.02, t, t + 0.02))
                .unwrap()
        })
        .collect()
}

fn controllers(c: &mut Criterion) {
    for layout in [Layout::Single, Layout::Paired] {
        let model = ProcessModel::rosi(layout);
        let config = PfcConfig {
            layout,
            ..PfcConfig::default()
        };
        assert_eq!(config.basis_functions, 3);
        assert_eq!(config.coincidence_points.len(), 10);
        assert_eq!(config.horizon, 3.0);
        let data = samples(&model);
        let setpoint = Setpoint::lift(0.6, 0.8);
        let mut pfc = Pfc::new(config.clone(), model.clone()).unwrap();
        let mut k = 0;
        bench_both(c, &format!("pfc_step_{layout:?}").to_lowercase(), || {
            k = (k + 1) % data.len();
            pfc.step(black_box(&data[k]), &setpoint).unwrap()
        });
        let qp = QpConfig::default();
        assert_eq!(qp.horizon_steps, 40);
        let rated = PfcConfig {
            rate_limit: Some(1.0),
            ..config
        };
        let mut ctl = QpController::new(rated, qp, model).unwrap();
        let iterations: Vec<_> = data
            .iter()
            .map(|m| ctl.step(m, &setpoint).unwrap().outcome)
            .collect();
        assert!(iterations.iter().all(|o| o.solved()));
        println!(
            "{layout:?} QP outcomes over the sweep: {:?}",
            &iterations[..4]
        );
        let mut k = 0;
        bench_both(c, &format!("qp_step_n40_{layout:?}").to_lowercase(), || {
            k = (k + 1) % data.len();
            ctl.step(black_box(&data[k]), &setpoint).unwrap()
        });
    }
}

criterion_group!(benches, controllers);
criterion_main!(benches);
