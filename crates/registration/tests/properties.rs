//! Property tests: exact recovery, noise bounds, order independence, method agreement,
//! inverse round trips, path transforms.
#![allow(clippy::unwrap_used)]

use nalgebra::{
    Isometry3, IsometryMatrix3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3,
};
use proptest::prelude::*;
use rand::{Rng, SeedableRng, seq::SliceRandom};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use robocal_registration::{
    AffineTransform, Base, FitOptions, Object, Real, Transform, Virtual, fit_affine, fit_rigid,
    fit_similarity, fit_three_point, frame_from_three_points, polar_decomposition,
    real_from_virtual, transform_path, transform_path_into,
};

fn random_isometry(rng: &mut ChaCha8Rng) -> Isometry3<f64> {
    let axis = Vector3::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
    );
    let angle = rng.random_range(0.0..std::f64::consts::PI);
    let t = Vector3::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
    );
    let rot = UnitQuaternion::from_scaled_axis(axis.normalize() * angle);
    Isometry3::from_parts(Translation3::from(t), rot)
}

/// Points uniformly in a 0.5 m cube around a random centre: non-degenerate for n >= 4.
fn random_points(rng: &mut ChaCha8Rng, n: usize) -> Vec<Point3<f64>> {
    let c = Vector3::new(
        rng.random_range(-0.5..0.5),
        rng.random_range(-0.5..0.5),
        rng.random_range(-0.5..0.5),
    );
    (0..n)
        .map(|_| {
            Point3::from(
                c + Vector3::new(
                    rng.random_range(-0.25..0.25),
                    rng.random_range(-0.25..0.25),
                    rng.random_range(-0.25..0.25),
                ),
            )
        })
        .collect()
}

fn opts() -> FitOptions {
    FitOptions::default()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn exact_data_is_recovered(seed in any::<u64>(), n in 4usize..40) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let truth = random_isometry(&mut rng);
        let object = random_points(&mut rng, n);
        let base: Vec<_> = object.iter().map(|p| truth * p).collect();
        let rigid = fit_rigid::<Base, Object>(&base, &object, &opts()).unwrap();
        let err = (rigid.transform.to_matrix4() - truth.to_homogeneous()).abs().max();
        prop_assert!(err < 1e-9, "rigid error {err}");
        prop_assert!(rigid.diagnostics.max_m < 1e-9);
        let affine = fit_affine::<Base, Object>(&base, &object, &opts()).unwrap();
        // The affine fit of rigid data is the rigid fit.
        let err = (affine.transform.to_matrix4() - rigid.transform.to_matrix4()).abs().max();
        prop_assert!(err < 1e-9, "affine vs rigid {err}");
        prop_assert!(affine.polar.orthonormality_error < 1e-9);
        let sim = fit_similarity::<Base, Object>(&base, &object, &opts()).unwrap();
        prop_assert!((sim.scale - 1.0).abs() < 1e-9);
        // Three-point method on the first three points agrees on exact data.
        let three = fit_three_point::<Base, Object>(&base[..3], &object[..3], &opts()).unwrap();
        let err = (three.transform.to_matrix4() - truth.to_homogeneous()).abs().max();
        prop_assert!(err < 1e-9, "three-point {err}");
        prop_assert!(rigid.diagnostics.outliers.is_empty());
    }

    #[test]
    fn similarity_recovers_scale(seed in any::<u64>(), scale in 0.5f64..2.0) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let truth = random_isometry(&mut rng);
        let object = random_points(&mut rng, 8);
        let base: Vec<_> = object
            .iter()
            .map(|p| truth * Point3::from(p.coords * scale))
            .collect();
        let sim = fit_similarity::<Base, Object>(&base, &object, &opts()).unwrap();
        prop_assert!((sim.scale - scale).abs() < 1e-9);
        prop_assert!(sim.diagnostics.max_m < 1e-9);
        let affine = fit_affine::<Base, Object>(&base, &object, &opts()).unwrap();
        prop_assert!((affine.polar.singular_values - Vector3::repeat(scale)).abs().max() < 1e-9);
    }

    #[test]
    fn noise_error_scales_with_sigma_over_sqrt_n(seed in any::<u64>(), n in 6usize..200, sigma_mm in 0.01f64..1.0) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let sigma = sigma_mm * 1e-3;
        let truth = random_isometry(&mut rng);
        let object = random_points(&mut rng, n);
        let normal = Normal::new(0.0, sigma).unwrap();
        let base: Vec<_> = object
            .iter()
            .map(|p| {
                truth * p
                    + Vector3::new(normal.sample(&mut rng), normal.sample(&mut rng), normal.sample(&mut rng))
            })
            .collect();
        let fit = fit_rigid::<Base, Object>(&base, &object, &opts()).unwrap();
        let spread = fit.diagnostics.conditioning.source_spread_m;
        // Rotation error ~ sigma / (sqrt(n) * spread); 6 is a >5-sigma margin of a chi(3).
        let rot_err = fit.transform.isometry().rotation.angle_to(&truth.rotation);
        let rot_bound = 6.0 * sigma / ((n as f64).sqrt() * spread[2]);
        prop_assert!(rot_err < rot_bound, "rotation {rot_err} >= {rot_bound}");
        // Translation error at the centroid ~ sigma / sqrt(n).
        let c = Point3::from(object.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n as f64);
        let t_err = (fit.transform.transform_point(&c) - truth * c).norm();
        let t_bound = 6.0 * sigma / (n as f64).sqrt();
        prop_assert!(t_err < t_bound, "translation {t_err} >= {t_bound}");
        // The RMS residual estimates sigma * sqrt(3 (n - 2) / n) or so.
        prop_assert!(fit.diagnostics.rms_m < 3.0 * sigma * 3f64.sqrt());
    }

    #[test]
    fn point_order_does_not_matter(seed in any::<u64>(), n in 4usize..30) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let truth = random_isometry(&mut rng);
        let object = random_points(&mut rng, n);
        let normal = Normal::new(0.0, 1e-3).unwrap();
        let base: Vec<_> = object
            .iter()
            .map(|p| truth * p + Vector3::new(normal.sample(&mut rng), normal.sample(&mut rng), normal.sample(&mut rng)))
            .collect();
        let mut order: Vec<usize> = (0..n).collect();
        order.shuffle(&mut rng);
        let base2: Vec<_> = order.iter().map(|&i| base[i]).collect();
        let object2: Vec<_> = order.iter().map(|&i| object[i]).collect();
        let a = fit_rigid::<Base, Object>(&base, &object, &opts()).unwrap();
        let b = fit_rigid::<Base, Object>(&base2, &object2, &opts()).unwrap();
        prop_assert!((a.transform.to_matrix4() - b.transform.to_matrix4()).abs().max() < 1e-12);
        let a = fit_affine::<Base, Object>(&base, &object, &opts()).unwrap();
        let b = fit_affine::<Base, Object>(&base2, &object2, &opts()).unwrap();
        prop_assert!((a.transform.to_matrix4() - b.transform.to_matrix4()).abs().max() < 1e-10);
        // Leave-one-out values follow their points.
        for (k, &i) in order.iter().enumerate() {
            match (a.diagnostics.leave_one_out_m[i], b.diagnostics.leave_one_out_m[k]) {
                (Some(x), Some(y)) => prop_assert!((x - y).abs() < 1e-9),
                (x, y) => prop_assert_eq!(x.is_some(), y.is_some()),
            }
        }
    }

    #[test]
    fn inverse_round_trips(seed in any::<u64>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let a_from_b: Transform<Base, Real> = Transform::from_isometry(random_isometry(&mut rng));
        let id = a_from_b.inverse() * a_from_b;
        prop_assert!((id.to_matrix4() - nalgebra::Matrix4::identity()).abs().max() < 1e-12);
        let mut l = Matrix3::from_fn(|_, _| rng.random_range(-1.0..1.0));
        l += Matrix3::identity() * 2.0;
        let affine: AffineTransform<Base, Real> =
            AffineTransform::new(l, Vector3::new(0.1, 0.2, 0.3)).unwrap();
        let id = affine.try_inverse().unwrap() * affine;
        prop_assert!((id.to_matrix4() - nalgebra::Matrix4::identity()).abs().max() < 1e-10);
    }

    #[test]
    fn path_transform_matches_pointwise(seed in any::<u64>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let rigid: Transform<Real, Virtual> = Transform::from_isometry(random_isometry(&mut rng));
        let poses: Vec<Isometry3<f64>> = (0..10).map(|_| random_isometry(&mut rng)).collect();
        let out = transform_path(&rigid.to_affine(), &poses);
        for (p, q) in poses.iter().zip(&out.poses) {
            let expected = rigid.isometry() * p;
            prop_assert!((expected.to_homogeneous() - q.to_homogeneous()).abs().max() < 1e-12);
        }
        prop_assert!(out.axis_deviation_rad.iter().all(|d| *d < 1e-9));
        // An affine map: the re-orthonormalised orientation is the polar factor of L R.
        let l = rigid.rotation_matrix() * Matrix3::new(1.01, 0.002, 0.0, 0.0, 0.99, 0.003, 0.001, 0.0, 1.0);
        let affine: AffineTransform<Real, Virtual> = AffineTransform::new(l, Vector3::zeros()).unwrap();
        let out = transform_path(&affine, &poses);
        for (p, q) in poses.iter().zip(&out.poses) {
            let skewed = l * p.rotation.to_rotation_matrix().matrix();
            let nearest = polar_decomposition(&skewed);
            let got = q.rotation.to_rotation_matrix();
            prop_assert!((nearest.rotation.matrix() - got.matrix()).abs().max() < 1e-10);
            prop_assert!((nearest.distance_to_rotation - out.polar.distance_to_rotation).abs() < 1e-10);
        }
        // The allocation-free form agrees.
        let mats: Vec<IsometryMatrix3<f64>> = poses
            .iter()
            .map(|p| IsometryMatrix3::from_parts(p.translation, p.rotation.to_rotation_matrix()))
            .collect();
        let mut buf = vec![IsometryMatrix3::identity(); mats.len()];
        transform_path_into(&affine, &mats, &mut buf).unwrap();
        for (a, b) in buf.iter().zip(&out.poses) {
            prop_assert!((a.to_homogeneous() - b.to_homogeneous()).abs().max() < 1e-10);
        }
    }
}

#[test]
fn three_point_frame_is_the_controller_definition() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let truth = random_isometry(&mut rng);
    // Canonical object points: origin, on +X, in XY with y > 0.
    let object = [
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(0.4, 0.0, 0.0),
        Point3::new(0.1, 0.25, 0.0),
    ];
    let base: Vec<_> = object.iter().map(|p| truth * p).collect();
    let frame = frame_from_three_points::<Base, Object>(&base[0], &base[1], &base[2]).unwrap();
    assert!((frame.to_matrix4() - truth.to_homogeneous()).abs().max() < 1e-12);
}

#[test]
fn outlier_is_flagged_by_leave_one_out() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let truth = random_isometry(&mut rng);
    let object = random_points(&mut rng, 10);
    let normal = Normal::new(0.0, 1e-5).unwrap();
    let mut base: Vec<_> = object
        .iter()
        .map(|p| {
            truth * p
                + Vector3::new(
                    normal.sample(&mut rng),
                    normal.sample(&mut rng),
                    normal.sample(&mut rng),
                )
        })
        .collect();
    base[4] += Vector3::new(0.005, -0.003, 0.002);
    for diagnostics in [
        fit_rigid::<Base, Object>(&base, &object, &opts())
            .unwrap()
            .diagnostics,
        fit_affine::<Base, Object>(&base, &object, &opts())
            .unwrap()
            .diagnostics,
    ] {
        assert_eq!(
            diagnostics.outliers,
            vec![4],
            "{:?} {:?}",
            diagnostics.leave_one_out_m,
            diagnostics.warnings
        );
        let loo = diagnostics.leave_one_out_m[4].unwrap();
        assert!(loo > 0.005, "leave-one-out {loo}");
    }
}

#[test]
fn leave_one_out_matches_refits() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let truth = random_isometry(&mut rng);
    let object = random_points(&mut rng, 9);
    let normal = Normal::new(0.0, 1e-3).unwrap();
    let base: Vec<_> = object
        .iter()
        .map(|p| {
            truth * p
                + Vector3::new(
                    normal.sample(&mut rng),
                    normal.sample(&mut rng),
                    normal.sample(&mut rng),
                )
        })
        .collect();
    let rigid = fit_rigid::<Base, Object>(&base, &object, &opts()).unwrap();
    let affine = fit_affine::<Base, Object>(&base, &object, &opts()).unwrap();
    for i in 0..base.len() {
        let b: Vec<_> = (0..base.len())
            .filter(|&k| k != i)
            .map(|k| base[k])
            .collect();
        let o: Vec<_> = (0..base.len())
            .filter(|&k| k != i)
            .map(|k| object[k])
            .collect();
        let r = fit_rigid::<Base, Object>(&b, &o, &opts()).unwrap();
        let expected = (base[i] - r.transform.transform_point(&object[i])).norm();
        assert!((rigid.diagnostics.leave_one_out_m[i].unwrap() - expected).abs() < 1e-12);
        let a = fit_affine::<Base, Object>(&b, &o, &opts()).unwrap();
        let expected = (base[i] - a.transform.transform_point(&object[i])).norm();
        assert!((affine.diagnostics.leave_one_out_m[i].unwrap() - expected).abs() < 1e-10);
    }
}

#[test]
fn compound_transform_of_fig_3_2() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let base_from_real: Transform<Base, Real> = Transform::from_isometry(random_isometry(&mut rng));
    let real_from_virtual_truth: Transform<Real, Virtual> =
        Transform::from_isometry(random_isometry(&mut rng));
    let base_from_virtual = base_from_real * real_from_virtual_truth;
    let got =
        real_from_virtual(&base_from_real.to_affine(), &base_from_virtual.to_affine()).unwrap();
    assert!(
        (got.to_matrix4() - real_from_virtual_truth.to_matrix4())
            .abs()
            .max()
            < 1e-12
    );
}
