//! Criterion benches: rigid and affine fits for 7, 100 and 10,000 pairs (diagnostics
//! included), and transforming a 100,000-pose path (goal: under 5 ms on one core).
#![allow(clippy::unwrap_used)]

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::{Isometry3, IsometryMatrix3, Matrix3, Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robocal_registration::{
    AffineTransform, Base, FitOptions, Object, Real, Virtual, fit_affine, fit_rigid,
    transform_path, transform_path_into,
};

fn pairs(n: usize) -> (Vec<Point3<f64>>, Vec<Point3<f64>>) {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let truth = Isometry3::new(Vector3::new(0.3, 0.2, 0.4), Vector3::new(0.1, -0.3, 2.0));
    let object: Vec<Point3<f64>> = (0..n)
        .map(|_| {
            Point3::new(
                rng.random_range(-0.2..0.2),
                rng.random_range(-0.2..0.2),
                rng.random_range(-0.05..0.05),
            )
        })
        .collect();
    let base = object
        .iter()
        .map(|p| truth * p + Vector3::new(rng.random_range(-1e-4..1e-4), 0.0, 0.0))
        .collect();
    (base, object)
}

fn fits(c: &mut Criterion) {
    let options = FitOptions::default();
    let mut group = c.benchmark_group("fit");
    for n in [7usize, 100, 10_000] {
        let (base, object) = pairs(n);
        group.bench_with_input(BenchmarkId::new("rigid", n), &n, |b, _| {
            b.iter(|| {
                fit_rigid::<Base, Object>(black_box(&base), black_box(&object), &options).unwrap()
            })
        });
        group.bench_with_input(BenchmarkId::new("affine", n), &n, |b, _| {
            b.iter(|| {
                fit_affine::<Base, Object>(black_box(&base), black_box(&object), &options).unwrap()
            })
        });
    }
    group.finish();
}

fn paths(c: &mut Criterion) {
    let n = 100_000;
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let poses: Vec<Isometry3<f64>> = (0..n)
        .map(|_| {
            Isometry3::new(
                Vector3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    0.5,
                ),
                Vector3::new(
                    rng.random_range(-3.0..3.0),
                    rng.random_range(-1.0..1.0),
                    0.2,
                ),
            )
        })
        .collect();
    let matrices: Vec<IsometryMatrix3<f64>> = poses
        .iter()
        .map(|p| IsometryMatrix3::from_parts(p.translation, p.rotation.to_rotation_matrix()))
        .collect();
    let l = Matrix3::new(
        0.9962, 0.0030, 0.0871, 0.0, 0.9994, -0.0349, -0.0872, 0.0348, 0.9956,
    );
    let real_from_virtual: AffineTransform<Real, Virtual> =
        AffineTransform::new(l, Vector3::new(0.01004, 0.0056, 0.0018)).unwrap();
    let mut out = vec![IsometryMatrix3::identity(); n];
    let mut group = c.benchmark_group("path");
    group.bench_function("transform_path_into/100000", |b| {
        b.iter(|| transform_path_into(&real_from_virtual, black_box(&matrices), &mut out).unwrap())
    });
    group.bench_function("transform_path/100000", |b| {
        b.iter(|| transform_path(&real_from_virtual, black_box(&poses)))
    });
    group.finish();
}

criterion_group!(benches, fits, paths);
criterion_main!(benches);
