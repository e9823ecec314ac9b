//! Property tests: Jacobians against finite differences, pose-vector round trips,
//! manipulability identities, DH against URDF, base and tool composition.
#![allow(clippy::unwrap_used)]

use nalgebra::{Isometry3, Matrix6xX, Rotation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use robocal_kinematics::pose::{
    PoseConvention, matrix_from_rpy, pose_from_vector, pose_from_xyzrpy, rpy_from_matrix,
    vector_from_pose, xyzrpy_from_pose,
};
use robocal_kinematics::{
    BUILTIN_ROBOTS, DhConvention, JointKind, Manipulability, Robot, builtin, robot_from_urdf_str,
    yoshikawa,
};

const ROBOTS: [&str; 4] = ["indy7", "ur5e", "puma560", "panda"];

/// Joint values within the limits of `robot` (unlimited joints: within +-pi), from unit samples.
fn joints_within_limits(robot: &Robot, unit: &[f64]) -> Vec<f64> {
    robot
        .limits()
        .zip(unit)
        .map(|(lim, u)| {
            let (lo, hi) = if lim.is_unlimited() {
                (-std::f64::consts::PI, std::f64::consts::PI)
            } else {
                (lim.lower.max(-6.3), lim.upper.min(6.3))
            };
            lo + (hi - lo) * u
        })
        .collect()
}

/// Central finite differences of FK: columns `[dp/dq; omega]` with omega from the log map.
fn numeric_jacobian(robot: &Robot, q: &[f64], h: f64) -> Matrix6xX<f64> {
    let n = q.len();
    let mut j = Matrix6xX::zeros(n);
    for i in 0..n {
        let mut qp = q.to_vec();
        let mut qm = q.to_vec();
        qp[i] += h;
        qm[i] -= h;
        let tp = robot.fk(&qp).unwrap();
        let tm = robot.fk(&qm).unwrap();
        let dp = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
        let dr = (tp.rotation * tm.rotation.inverse()).scaled_axis() / (2.0 * h);
        j.fixed_view_mut::<3, 1>(0, i).copy_from(&dp);
        j.fixed_view_mut::<3, 1>(3, i).copy_from(&dr);
    }
    j
}

fn arb_unit(n: usize) -> impl Strategy<Value = Vec<f64>> {
    proptest::collection::vec(0.0..1.0_f64, n)
}

fn arb_pose() -> impl Strategy<Value = Isometry3<f64>> {
    (
        proptest::array::uniform3(-2.0..2.0_f64),
        proptest::array::uniform3(-1.0..1.0_f64),
        0.0..std::f64::consts::PI,
    )
        .prop_map(|(t, axis, angle)| {
            let axis = Vector3::from(axis);
            let rot = if axis.norm() < 1e-3 {
                UnitQuaternion::identity()
            } else {
                UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle)
            };
            Isometry3::from_parts(Vector3::from(t).into(), rot)
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn the_fk_pass_gives_the_pose_and_joint_axes_and_completes_to_the_jacobian(
        robot_idx in 0..4usize,
        unit in arb_unit(7),
        with_tool in any::<bool>(),
    ) {
        let mut robot = builtin(ROBOTS[robot_idx]).unwrap();
        if with_tool {
            robot = robot.with_tool(pose_from_xyzrpy([0.01, -0.02, 0.1, 0.1, -0.2, 0.3])).unwrap();
        }
        let q = joints_within_limits(&robot, &unit[..robot.n_joints()]);
        let mut axes = Matrix6xX::zeros(0);
        let tcp = robot.fk_axes_into(&q, &mut axes).unwrap();
        // The same values as FK (without a tool a zero may differ in sign, which == ignores).
        prop_assert_eq!(tcp.to_homogeneous(), robot.fk_matrix(&q).unwrap().to_homogeneous());
        // Column i: joint i's origin and axis, recomputed from the joints' own transforms.
        let mut before_motion = *robot.base();
        for (i, joint) in robot.joints().iter().enumerate() {
            before_motion *= joint.before;
            let p = before_motion.translation.vector;
            let z = before_motion.rotation * Vector3::z();
            let col = axes.column(i);
            let err = (col.fixed_rows::<3>(0) - p).norm() + (col.fixed_rows::<3>(3) - z).norm();
            prop_assert!(err < 1e-12, "{}: joint {i}: {err:e}", robot.name());
            let motion = match joint.kind {
                JointKind::Revolute => Isometry3::rotation(Vector3::z() * (q[i] + joint.offset)),
                JointKind::Prismatic => Isometry3::translation(0.0, 0.0, q[i] + joint.offset),
            };
            before_motion = before_motion * motion * joint.after;
        }
        robot.complete_jacobian(&tcp.translation.vector, &mut axes);
        prop_assert_eq!(axes, robot.jacobian(&q).unwrap());
    }

    #[test]
    fn geometric_jacobian_matches_finite_differences(robot_idx in 0..4usize, unit in arb_unit(7)) {
        let robot = builtin(ROBOTS[robot_idx]).unwrap()
            .with_tool(pose_from_xyzrpy([0.01, -0.02, 0.1, 0.1, -0.2, 0.3])).unwrap();
        let q = joints_within_limits(&robot, &unit[..robot.n_joints()]);
        let analytic = robot.jacobian(&q).unwrap();
        let numeric = numeric_jacobian(&robot, &q, 1e-6);
        let err = (&analytic - &numeric).abs().max();
        prop_assert!(err < 1e-7, "{}: max |J - J_fd| = {err:e} at q = {q:?}", robot.name());
    }

    #[test]
    fn no_tcp_lies_beyond_the_reach_bound(robot_idx in 0..5usize, unit in arb_unit(7)) {
        let robot = if robot_idx < 4 {
            builtin(ROBOTS[robot_idx]).unwrap()
                .with_tool(pose_from_xyzrpy([0.01, -0.02, 0.1, 0.1, -0.2, 0.3])).unwrap()
        } else {
            // Prismatic joint p3 (limits +-2 m) and skew axes; q4 is unlimited but revolute.
            robot_from_urdf_str(SKEW_URDF, None, None).unwrap()
        };
        let bound = robot.reach_bound_m();
        prop_assert!(bound.is_finite() && bound > 0.0);
        let mut q = joints_within_limits(&robot, &unit[..robot.n_joints()]);
        for (v, j) in q.iter_mut().zip(robot.joints()) {
            if j.kind == JointKind::Prismatic {
                // The farthest end of the travel as well as points inside it.
                *v = if unit[0] < 0.5 { j.limits.lower } else { j.limits.upper };
            }
        }
        let tcp = robot.fk(&q).unwrap();
        let dist = (tcp.translation.vector - robot.base().translation.vector).norm();
        prop_assert!(dist <= bound * (1.0 + 1e-12), "{}: {dist} m > bound {bound} m", robot.name());
    }

    #[test]
    fn urdf_chain_with_skew_axes_prismatic_and_fixed_joints_matches_finite_differences(q in proptest::collection::vec(-1.5..1.5_f64, 5)) {
        let robot = robot_from_urdf_str(SKEW_URDF, None, None).unwrap();
        let analytic = robot.jacobian(&q).unwrap();
        let numeric = numeric_jacobian(&robot, &q, 1e-6);
        let err = (&analytic - &numeric).abs().max();
        prop_assert!(err < 1e-7, "max |J - J_fd| = {err:e} at q = {q:?}");
        // A prismatic column has no angular part.
        prop_assert!(analytic.fixed_view::<3, 1>(3, 2).norm() == 0.0);
    }

    #[test]
    fn urdf_fk_equals_the_composed_joint_transforms(q in proptest::collection::vec(-1.5..1.5_f64, 5)) {
        // Independent of the reader's z-alignment: origin * Rot(axis, q) or origin * Trans(axis q).
        let o = |xyz: [f64; 3], rpy: [f64; 3]| pose_from_xyzrpy([xyz[0], xyz[1], xyz[2], rpy[0], rpy[1], rpy[2]]);
        let rot = |axis: [f64; 3], angle: f64| {
            Isometry3::from_parts(
                nalgebra::Translation3::identity(),
                UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(Vector3::from(axis)), angle),
            )
        };
        let slide = |axis: [f64; 3], d: f64| {
            Isometry3::translation(0.0, 0.0, 0.0) * nalgebra::Translation3::from(Vector3::from(axis).normalize() * d)
        };
        let expected = o([0.1, 0.2, 0.3], [0.1, 0.2, 0.3])
            * o([0.0, 0.0, 0.2], [0.0; 3]) * rot([0.3, 0.5, 0.8], q[0])
            * o([0.3, 0.0, 0.1], [0.5, -0.4, 1.2]) * rot([0.0, 0.0, -1.0], q[1])
            * o([0.0, 0.1, 0.0], [0.0, 0.3, 0.0]) * slide([1.0, 0.0, 1.0], q[2])
            * o([0.05, 0.0, 0.0], [0.0, 0.0, 0.7])
            * o([0.0, 0.0, 0.25], [-0.6, 0.0, 0.0]) * rot([0.0, 1.0, 0.0], q[3])
            * o([0.1, 0.1, 0.1], [0.0; 3]) * rot([-1.0, 0.0, 0.0], q[4])
            * o([0.0, 0.0, 0.12], [0.2, 0.0, 0.0]);
        let robot = robot_from_urdf_str(SKEW_URDF, None, None).unwrap();
        let got = robot.fk(&q).unwrap();
        prop_assert!((got.translation.vector - expected.translation.vector).norm() < 1e-12);
        prop_assert!(got.rotation.angle_to(&expected.rotation) < 1e-12);
        prop_assert!(robot.joints()[3].limits.is_unlimited());
    }

    #[test]
    fn tool_frame_jacobian_is_the_rotated_world_jacobian(robot_idx in 0..4usize, unit in arb_unit(7)) {
        let robot = builtin(ROBOTS[robot_idx]).unwrap();
        let q = joints_within_limits(&robot, &unit[..robot.n_joints()]);
        let world = robot.jacobian(&q).unwrap();
        let tool = robot.jacobian_tool(&q).unwrap();
        let r = robot.fk(&q).unwrap().rotation.to_rotation_matrix();
        for i in 0..q.len() {
            let v = r * tool.fixed_view::<3, 1>(0, i).into_owned();
            let w = r * tool.fixed_view::<3, 1>(3, i).into_owned();
            prop_assert!((v - world.fixed_view::<3, 1>(0, i)).norm() < 1e-12);
            prop_assert!((w - world.fixed_view::<3, 1>(3, i)).norm() < 1e-12);
        }
    }

    #[test]
    fn analytic_rpy_jacobian_matches_finite_differences_of_the_pose_vector(unit in arb_unit(6)) {
        let robot = builtin("indy7").unwrap();
        let q = joints_within_limits(&robot, &unit);
        let tcp = robot.fk(&q).unwrap();
        let p0 = xyzrpy_from_pose(&tcp);
        prop_assume!(p0[4].cos().abs() > 0.1); // away from gimbal lock
        prop_assume!(p0[3].abs() < 3.0 && p0[5].abs() < 3.0); // away from the +-pi wrap
        let mut ja = Matrix6xX::zeros(6);
        robot.analytic_jacobian_rpy_into(&q, &mut ja).unwrap();
        let h = 1e-6;
        for i in 0..6 {
            let mut qp = q.clone();
            let mut qm = q.clone();
            qp[i] += h;
            qm[i] -= h;
            let pp = xyzrpy_from_pose(&robot.fk(&qp).unwrap());
            let pm = xyzrpy_from_pose(&robot.fk(&qm).unwrap());
            for k in 0..6 {
                let fd = (pp[k] - pm[k]) / (2.0 * h);
                prop_assert!((fd - ja[(k, i)]).abs() < 1e-5 * (1.0 + fd.abs()), "J_a[{k},{i}] = {} vs {fd}", ja[(k, i)]);
            }
        }
    }

    #[test]
    fn yoshikawa_is_the_product_of_singular_values(robot_idx in 0..4usize, unit in arb_unit(7)) {
        let robot = builtin(ROBOTS[robot_idx]).unwrap();
        let q = joints_within_limits(&robot, &unit[..robot.n_joints()]);
        let j = robot.jacobian(&q).unwrap();
        let m = Manipulability::of(&j);
        let product: f64 = m.singular_values().iter().product();
        prop_assert!((m.yoshikawa - product).abs() <= 1e-12 * (1.0 + product));
        prop_assert!((yoshikawa(&j) - product).abs() <= 1e-9 * (1.0 + product), "det form {} vs {}", yoshikawa(&j), product);
        // Independent check of the singular values: their squares are the eigenvalues of J J^T.
        let eig = robocal_kinematics::jjt(&j).symmetric_eigen();
        let mut ev: Vec<f64> = eig.eigenvalues.iter().copied().collect();
        ev.sort_by(|a, b| b.total_cmp(a));
        for (s, e) in m.singular_values().iter().zip(&ev) {
            prop_assert!((s * s - e).abs() < 1e-10 * (1.0 + e));
        }
        prop_assert!(m.singular_values().windows(2).all(|w| w[0] >= w[1]));
    }

    #[test]
    fn rpy_round_trip(pose in arb_pose()) {
        let v = xyzrpy_from_pose(&pose);
        let back = pose_from_xyzrpy(v);
        prop_assert!(back.rotation.angle_to(&pose.rotation) < 1e-12);
        prop_assert!((back.translation.vector - pose.translation.vector).norm() < 1e-15);
    }

    #[test]
    fn every_convention_round_trips(pose in arb_pose(), conv in 0..4usize) {
        let convention = [PoseConvention::Rpy, PoseConvention::KukaAbc, PoseConvention::Quaternion, PoseConvention::RotationVector][conv];
        let v = vector_from_pose(convention, &pose);
        prop_assert_eq!(v.len(), convention.len());
        let back = pose_from_vector(convention, &v).unwrap();
        prop_assert!(back.rotation.angle_to(&pose.rotation) < 1e-12, "{convention:?}");
        prop_assert!((back.translation.vector - pose.translation.vector).norm() < 1e-15);
    }

    #[test]
    fn rpy_is_exact_at_and_near_gimbal_lock(u in -3.1..3.1_f64, w in -3.1..3.1_f64, sign in prop::bool::ANY, eps_exp in -16.0..-2.0_f64) {
        let eps = if eps_exp < -15.5 { 0.0 } else { 10f64.powf(eps_exp) };
        let pitch = if sign { std::f64::consts::FRAC_PI_2 - eps } else { -std::f64::consts::FRAC_PI_2 + eps };
        let r = matrix_from_rpy([u, pitch, w]);
        let [u2, v2, w2] = rpy_from_matrix(&r);
        let r2 = matrix_from_rpy([u2, v2, w2]);
        prop_assert!((r - r2).abs().max() < 1e-14, "rebuilt matrix differs by {:e}", (r - r2).abs().max());
        prop_assert!((v2 - pitch).abs() < 1e-7);
    }

    #[test]
    fn rpy_matches_the_fixed_axis_product(u in -3.1..3.1_f64, v in -1.5..1.5_f64, w in -3.1..3.1_f64) {
        let expected = Rotation3::from_axis_angle(&Vector3::z_axis(), w)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), v)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), u);
        prop_assert!((matrix_from_rpy([u, v, w]) - expected.matrix()).abs().max() < 1e-14);
        let [u2, v2, w2] = rpy_from_matrix(expected.matrix());
        prop_assert!((u2 - u).abs() < 1e-9 && (v2 - v).abs() < 1e-9 && (w2 - w).abs() < 1e-9);
    }

    #[test]
    fn dh_and_urdf_forms_agree(unit in arb_unit(6)) {
        let dh = builtin("indy7").unwrap();
        let urdf = robot_from_urdf_str(INDY7_URDF, None, None).unwrap();
        let q = joints_within_limits(&dh, &unit);
        let a = dh.fk(&q).unwrap();
        let b = urdf.fk(&q).unwrap();
        prop_assert!((a.translation.vector - b.translation.vector).norm() < 1e-12);
        prop_assert!(a.rotation.angle_to(&b.rotation) < 1e-12);
        let ja = dh.jacobian(&q).unwrap();
        let jb = urdf.jacobian(&q).unwrap();
        prop_assert!((ja - jb).abs().max() < 1e-12);
    }

    #[test]
    fn standard_dh_and_generated_urdf_agree(robot_idx in 0..2usize, unit in arb_unit(6)) {
        let name = ["ur5e", "puma560"][robot_idx];
        let dh = builtin(name).unwrap();
        let urdf = robot_from_urdf_str(&standard_dh_urdf(name), None, None).unwrap();
        let q = joints_within_limits(&dh, &unit);
        let a = dh.fk(&q).unwrap();
        let b = urdf.fk(&q).unwrap();
        prop_assert!((a.translation.vector - b.translation.vector).norm() < 1e-12);
        prop_assert!(a.rotation.angle_to(&b.rotation) < 1e-12);
    }

    #[test]
    fn base_and_tool_compose(robot_idx in 0..4usize, unit in arb_unit(7), base in arb_pose(), tool in arb_pose()) {
        let plain = builtin(ROBOTS[robot_idx]).unwrap();
        let q = joints_within_limits(&plain, &unit[..plain.n_joints()]);
        let full = plain.clone().with_base(base).unwrap().with_tool(tool).unwrap();
        let expected = base * plain.fk(&q).unwrap() * tool;
        let got = full.fk(&q).unwrap();
        prop_assert!((got.translation.vector - expected.translation.vector).norm() < 1e-12);
        prop_assert!(got.rotation.angle_to(&expected.rotation) < 1e-12);
        let flange = full.fk_flange(&q).unwrap();
        prop_assert!((flange * tool).rotation.angle_to(&got.rotation) < 1e-12);
        // The last link frame is the flange.
        let frames = full.link_frames(&q).unwrap();
        let last = frames.last().unwrap();
        prop_assert!((last.translation.vector - flange.translation.vector).norm() < 1e-12);
        // Manipulability does not depend on where the base stands.
        let wa = plain.yoshikawa(&q).unwrap();
        let wb = plain.clone().with_base(base).unwrap().yoshikawa(&q).unwrap();
        prop_assert!((wa - wb).abs() < 1e-10 * (1.0 + wa));
    }
}

/// A chain with every feature the URDF reader folds: skew and negative axes, a prismatic
/// joint, fixed joints before, between and after the movable ones, and a continuous joint.
const SKEW_URDF: &str = r#"<robot name="skew">
  <link name="world"/><link name="mount"/><link name="a"/><link name="b"/><link name="c"/>
  <link name="c2"/><link name="d"/><link name="e"/><link name="tool"/>
  <joint name="f0" type="fixed"><parent link="world"/><child link="mount"/><origin xyz="0.1 0.2 0.3" rpy="0.1 0.2 0.3"/></joint>
  <joint name="r1" type="revolute"><parent link="mount"/><child link="a"/><origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0.3 0.5 0.8"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="r2" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0.3 0 0.1" rpy="0.5 -0.4 1.2"/>
    <axis xyz="0 0 -1"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="p3" type="prismatic"><parent link="b"/><child link="c"/><origin xyz="0 0.1 0" rpy="0 0.3 0"/>
    <axis xyz="1 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="f1" type="fixed"><parent link="c"/><child link="c2"/><origin xyz="0.05 0 0" rpy="0 0 0.7"/></joint>
  <joint name="r4" type="continuous"><parent link="c2"/><child link="d"/><origin xyz="0 0 0.25" rpy="-0.6 0 0"/>
    <axis xyz="0 1 0"/></joint>
  <joint name="r5" type="revolute"><parent link="d"/><child link="e"/><origin xyz="0.1 0.1 0.1" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="f2" type="fixed"><parent link="e"/><child link="tool"/><origin xyz="0 0 0.12" rpy="0.2 0 0"/></joint>
</robot>"#;

const INDY7_URDF: &str = include_str!("../../../fixtures/robots/indy7.urdf");

/// A URDF written independently from a standard DH table: joint `i`'s origin is the previous
/// row's `Tz(d) Tx(a) Rx(alpha)` (position `(a cos 0, 0, d)` rotated by nothing but `Rx`), and
/// the last row's part goes into a fixed joint to a flange link.
fn standard_dh_urdf(name: &str) -> String {
    let text = BUILTIN_ROBOTS.iter().find(|(n, _)| *n == name).unwrap().1;
    let spec = robocal_kinematics::ModelSpec::parse(text, None).unwrap();
    assert_eq!(spec.convention, DhConvention::StandardDh);
    let l = if spec.length_unit == "mm" { 1e-3 } else { 1.0 };
    let a_f = if spec.angle_unit == "deg" {
        std::f64::consts::PI / 180.0
    } else {
        1.0
    };
    let mut xml = String::from("<robot name=\"gen\"><link name=\"l0\"/>");
    let mut prev = (0.0, 0.0, 0.0); // (a, d, alpha) of the previous row
    for (i, j) in spec.joints.iter().enumerate() {
        assert_eq!(j.kind, JointKind::Revolute);
        let (a, d, alpha) = prev;
        xml.push_str(&format!(
            "<link name=\"l{}\"/><joint name=\"j{}\" type=\"continuous\"><parent link=\"l{}\"/><child link=\"l{}\"/>\
             <origin xyz=\"{a} 0 {d}\" rpy=\"{alpha} 0 0\"/><axis xyz=\"0 0 1\"/></joint>",
            i + 1, i + 1, i, i + 1
        ));
        // theta offsets are zero for these robots.
        assert_eq!(j.theta, 0.0);
        prev = (j.a * l, j.d * l, j.alpha * a_f);
    }
    let n = spec.joints.len();
    let (a, d, alpha) = prev;
    xml.push_str(&format!(
        "<link name=\"flange\"/><joint name=\"fix\" type=\"fixed\"><parent link=\"l{n}\"/><child link=\"flange\"/>\
         <origin xyz=\"{a} 0 {d}\" rpy=\"{alpha} 0 0\"/></joint></robot>"
    ));
    xml
}
