//! Criterion benchmarks of the kinematics hot paths.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Matrix6xX;
use robocal_kinematics::{Manipulability, builtin, yoshikawa};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    for name in ["indy7", "panda"] {
        let robot = builtin(name).expect("built-in robot");
        let n = robot.n_joints();
        let q: Vec<f64> = (0..n).map(|i| 0.3 + 0.17 * i as f64).collect();
        let mut jac = Matrix6xX::zeros(n);
        c.bench_function(&format!("{name}/fk"), |b| {
            b.iter(|| robot.fk(black_box(&q)))
        });
        c.bench_function(&format!("{name}/fk_matrix"), |b| {
            b.iter(|| robot.fk_matrix(black_box(&q)))
        });
        c.bench_function(&format!("{name}/fk+jacobian"), |b| {
            b.iter(|| {
                robot
                    .fk_jacobian_into(black_box(&q), &mut jac)
                    .map(|t| t.translation.x)
            })
        });
        robot.fk_jacobian_into(&q, &mut jac).expect("jacobian");
        c.bench_function(&format!("{name}/yoshikawa(J)"), |b| {
            b.iter(|| yoshikawa(black_box(&jac)))
        });
        c.bench_function(&format!("{name}/manipulability(J) full SVD"), |b| {
            b.iter(|| Manipulability::of(black_box(&jac)).yoshikawa)
        });
        c.bench_function(&format!("{name}/fk+jacobian+yoshikawa"), |b| {
            b.iter(|| {
                robot
                    .fk_jacobian_into(black_box(&q), &mut jac)
                    .expect("jacobian");
                yoshikawa(&jac)
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
