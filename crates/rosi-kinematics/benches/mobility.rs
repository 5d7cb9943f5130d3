//! One evaluation of height, height Jacobian and orientation Jacobian for four flippers.

use criterion::{Criterion, criterion_group, criterion_main};
use rosi_kinematics::{FlipperAngles, FlipperKinematics, RobotGeometry};
use std::hint::black_box;

fn mobility(c: &mut Criterion) {
    let kin = FlipperKinematics::new(&RobotGeometry::rosi());
    let theta = FlipperAngles::new(0.3, 0.9, 0.35, 0.8);
    c.bench_function("mobility_evaluate_4_flippers", |b| {
        b.iter(|| kin.evaluate(black_box(&theta)))
    });
    c.bench_function("paired_height_closed_form", |b| {
        b.iter(|| kin.paired_height(black_box(0.3), black_box(0.9)))
    });
}

criterion_group!(benches, mobility);
criterion_main!(benches);
