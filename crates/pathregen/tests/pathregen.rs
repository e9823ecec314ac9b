//! Properties of the check and regeneration, and every bad-input path.
#![allow(clippy::unwrap_used)]

use nalgebra::Isometry3;
use proptest::prelude::*;
use robocal_kinematics::builtin;
use robocal_pathregen::{
    Params, Path, PathError, Reason, Tag, Waypoint, follow_path, follow_path_with,
    regenerate_best_branch,
};

fn indy7() -> robocal_kinematics::Robot {
    builtin("indy7").unwrap()
}

/// Waypoints from FK along a joint trajectory `q0 + k dq`, as linear moves.
fn path_from_joints(q0: &[f64; 6], dq: &[f64; 6], n: usize) -> Path {
    let robot = indy7();
    Path::new(
        (0..n)
            .map(|k| {
                let q: Vec<f64> = q0.iter().zip(dq).map(|(a, d)| a + d * k as f64).collect();
                Waypoint::linear(robot.fk(&q).unwrap())
            })
            .collect(),
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, .. ProptestConfig::default() })]

    /// A path from a known joint trajectory far from singularities is feasible and
    /// regenerates to within epsilon; its waypoints come back on the trajectory.
    #[test]
    fn regular_paths_are_feasible(
        q0 in prop::array::uniform6(-0.6f64..0.6),
        dq in prop::array::uniform6(-0.04f64..0.04),
    ) {
        let robot = indy7();
        let mut q0 = q0;
        q0[2] -= 1.2; // elbow bent
        q0[4] -= 1.2; // wrist away from q5 = 0
        let path = path_from_joints(&q0, &dq, 4);
        for k in 0..40 {
            let q: Vec<f64> = q0.iter().zip(&dq).map(|(a, d)| a + d * k as f64 * 0.1).collect();
            prop_assume!(robot.yoshikawa(&q).unwrap() > 0.03);
        }
        let params = Params::default();
        let regen = follow_path(&robot, &path, &q0, &params).unwrap();
        let v = regen.verdict();
        prop_assert!(v.feasible, "{:?}", v.segments);
        prop_assert!(v.max_position_deviation_m <= params.position_tolerance_m);
        prop_assert!(v.max_rotation_deviation_rad <= params.rotation_tolerance_rad);
        for (k, &s) in regen.waypoint_samples.iter().enumerate() {
            let q_expected: Vec<f64> = q0.iter().zip(&dq).map(|(a, d)| a + d * k as f64).collect();
            let q = regen.sample_joints(s);
            let d = q.iter().zip(&q_expected).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            prop_assert!(d < 1e-3, "waypoint {k} off the trajectory by {d} rad");
        }
    }

    /// Transforming by the identity changes nothing.
    #[test]
    fn identity_transform_changes_nothing(
        q0 in prop::array::uniform6(-1.0f64..1.0),
    ) {
        let path = path_from_joints(&q0, &[0.05; 6], 3);
        prop_assert_eq!(path.transformed(&Isometry3::identity()), path.clone());
    }
}

/// A linear move through a constructed near-singular pose (q5 = 0: joints 4 and 6 parallel;
/// the Indy 7's wrist offsets keep `W` slightly above 0 there) is flagged, and the damped joint
/// step stays bounded.
#[test]
fn singular_pose_is_flagged_and_step_bounded() {
    let robot = indy7();
    let q_singular = [0.3, -0.2, -1.4, 0.4, 0.0, 0.2];
    assert!(robot.yoshikawa(&q_singular).unwrap() < 0.5 * Params::default().w0);
    // The joint move q5: -0.3 -> +0.3 rad through the singular wrist, written as one linear
    // move between its end poses: the straight line passes close to the singular pose.
    let mut q_a = q_singular;
    q_a[4] = -0.3;
    let mut q_b = q_singular;
    q_b[4] = 0.3;
    let path = Path::new(vec![
        Waypoint::linear(robot.fk(&q_a).unwrap()),
        Waypoint::linear(robot.fk(&q_b).unwrap()),
    ]);
    let start = q_a.to_vec();
    let params = Params::default();
    let regen = follow_path(&robot, &path, &start, &params).unwrap();
    let v = regen.verdict();
    assert!(!v.singular_regions.is_empty(), "no singular region found");
    assert!(v.min_manipulability < params.w0);
    let damped = regen.samples.iter().filter(|s| s.damping > 0.0).count();
    assert!(damped > 0);
    assert!(
        v.max_joint_step_rad < 0.2,
        "damped joint step {} rad per 1 mm sample",
        v.max_joint_step_rad
    );
    // Where the damping acts, the path is approximated, not abandoned: the deviation in the
    // singular regions stays within the allowed maximum.
    for r in &v.singular_regions {
        assert!(
            r.max_position_deviation_m <= params.max_deviation_position_m,
            "{r:?}"
        );
    }
}

#[test]
fn approach_segment_is_checked() {
    let robot = indy7();
    let q0 = [0.1, -0.3, -1.2, 0.2, -1.1, 0.3];
    let mut path = path_from_joints(&q0, &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 1);
    let mut down = path.waypoints[0].pose;
    down.translation.vector.z -= 0.05;
    path.waypoints
        .push(Waypoint::linear(down).with_tag(Tag::Approach));
    let v = follow_path(&robot, &path, &q0, &Params::default())
        .unwrap()
        .verdict();
    assert_eq!(v.approach_segments.len(), 1);
    let a = &v.approach_segments[0];
    assert!(a.preserved && (a.length_m - 0.05).abs() < 1e-12 && a.length_error_m < 1e-5);
}

#[test]
fn unreachable_waypoint_is_reported_not_an_error() {
    let robot = indy7();
    let q0 = [0.1, -0.3, -1.2, 0.2, -1.1, 0.3];
    let start = robot.fk(&q0).unwrap();
    let far = Isometry3::from_parts(nalgebra::Translation3::new(3.0, 0.0, 0.5), start.rotation);
    let path = Path::new(vec![Waypoint::linear(start), Waypoint::joint(far)]);
    let v = follow_path(&robot, &path, &q0, &Params::default())
        .unwrap()
        .verdict();
    assert!(!v.feasible);
    assert!(v.segments[0].reasons.contains(&Reason::Unreachable));
    assert!(v.segments[0].reasons.contains(&Reason::Deviation));
    assert!(!v.within_max_deviation);
}

// ---- bad input -----------------------------------------------------------------------------

#[test]
fn empty_paths_are_rejected() {
    let robot = indy7();
    let err = follow_path(&robot, &Path::default(), &[0.0; 6], &Params::default()).unwrap_err();
    assert!(matches!(err, PathError::EmptyPath { .. }));
}

#[test]
fn bad_start_and_parameters_are_rejected() {
    let robot = indy7();
    let q0 = [0.1, -0.3, -1.2, 0.2, -1.1, 0.3];
    let path = path_from_joints(&q0, &[0.01; 6], 2);
    let outside = [0.1, -0.3, -1.2, 0.2, -1.1, 4.0];
    let err = follow_path(&robot, &path, &outside, &Params::default()).unwrap_err();
    assert!(
        matches!(err, PathError::StartOutsideLimits { joint_idx: 5, .. }),
        "{err:?}"
    );
    // The message counts joints from 1 and gives the value in degrees as well.
    let msg = err.to_string();
    assert!(
        msg.starts_with("start joint 6 (") && msg.contains("= 4 rad (229.183118052 deg)"),
        "{msg}"
    );
    let err = follow_path(&robot, &path, &q0[..5], &Params::default()).unwrap_err();
    assert!(matches!(
        err,
        PathError::JointCount {
            expected: 6,
            got: 5,
            ..
        }
    ));
    let mut nan = q0;
    nan[1] = f64::NAN;
    let err = follow_path(&robot, &path, &nan, &Params::default()).unwrap_err();
    assert!(matches!(err, PathError::NonFinite { column: 2, .. }));
    let err = follow_path(
        &robot,
        &path,
        &q0,
        &Params {
            w0: -1.0,
            ..Params::default()
        },
    )
    .unwrap_err();
    assert!(matches!(
        err,
        PathError::InvalidParameter { name: "w0", .. }
    ));
    // A rule that cannot drive the chain: Newton-Raphson on the 7-joint Panda.
    let panda = builtin("panda").unwrap();
    let q7 = vec![0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.7];
    let p7 = Path::new(vec![Waypoint::linear(panda.fk(&q7).unwrap())]);
    let err = follow_path_with(
        &panda,
        &p7,
        &q7,
        &Params {
            rule: robocal_ik::StepRuleKind::Newton,
            ..Params::default()
        },
        &mut |_, _| {},
    )
    .unwrap_err();
    assert!(matches!(err, PathError::Ik(_)), "{err:?}");
}

#[test]
fn unreachable_start_without_joints_is_an_error() {
    let robot = indy7();
    let far = Isometry3::translation(5.0, 0.0, 0.0);
    let path = Path::new(vec![Waypoint::linear(far)]);
    let params = Params::default();
    let err = regenerate_best_branch(&robot, &path, None, &params).unwrap_err();
    assert!(
        matches!(err, PathError::NoStartConfiguration { .. }),
        "{err:?}"
    );
}

#[test]
fn kinematics_errors_pass_through() {
    // A model error from the kinematics crate surfaces as PathError::Kinematics.
    let err: PathError = robocal_kinematics::builtin("no-such-robot")
        .unwrap_err()
        .into();
    assert!(matches!(err, PathError::Kinematics(_)));
}

/// A two-line path with a waypoint at 1e12 mm: rejected before sampling (no up-front
/// reservation of 1e15 samples), naming segment 1 and its length in mm.
#[test]
fn a_far_waypoint_is_rejected_before_sampling() {
    let robot = indy7();
    let q0 = [0.1, -0.3, -1.2, 0.2, -1.1, 0.3];
    let a = robot.fk(&q0).unwrap();
    let far = Isometry3::translation(1e9, 0.0, 0.0); // 1e12 mm
    let path = Path::new(vec![
        Waypoint::linear(a),
        Waypoint::linear(far),
        Waypoint::linear(a),
    ]);
    let err = follow_path(&robot, &path, &q0, &Params::default()).unwrap_err();
    match &err {
        PathError::TooManySamples {
            segment,
            length_mm,
            limit,
            ..
        } => {
            assert_eq!(*segment, 1);
            assert!((length_mm - 1e12).abs() < 1e6, "{length_mm}");
            assert_eq!(*limit, robocal_pathregen::MAX_SAMPLES_PER_PATH);
        }
        other => panic!("{other:?}"),
    }
    let msg = err.to_string();
    assert!(
        msg.contains("segment 1") && msg.contains("mm long"),
        "{msg}"
    );
    // The branch search and a non-finite distance say the same.
    let params = Params::default();
    let err = regenerate_best_branch(&robot, &path, Some(&q0), &params).unwrap_err();
    assert!(
        matches!(err, PathError::TooManySamples { segment: 1, .. }),
        "{err:?}"
    );
}

/// Many short segments that add up to more than the limit are rejected too, at the segment
/// where the total crosses it.
#[test]
fn the_sample_limit_counts_the_whole_path() {
    let robot = indy7();
    let q0 = [0.1, -0.3, -1.2, 0.2, -1.1, 0.3];
    let a = robot.fk(&q0).unwrap();
    let mut b = a;
    b.translation.vector.x += 0.1;
    let params = Params {
        step_length_m: robocal_pathregen::MIN_STEP_LENGTH_M,
        ..Params::default()
    };
    // 1e5 samples per segment, 101 segments: just above 1e7.
    let waypoints = (0..102)
        .map(|k| Waypoint::linear(if k % 2 == 0 { a } else { b }))
        .collect();
    let err = follow_path(&robot, &Path::new(waypoints), &q0, &params).unwrap_err();
    assert!(
        matches!(err, PathError::TooManySamples { segment: 100, .. }),
        "{err:?}"
    );
}

/// A step below the floor (1e-9 mm) is rejected in millimetres.
#[test]
fn a_step_below_the_floor_is_rejected() {
    let robot = indy7();
    let q0 = [0.1, -0.3, -1.2, 0.2, -1.1, 0.3];
    let a = robot.fk(&q0).unwrap();
    let path = Path::new(vec![Waypoint::linear(a), Waypoint::linear(a)]);
    for (step, want) in [(1e-12, "got 0.000000001 mm"), (-5e-3, "got -5 mm")] {
        let params = Params {
            step_length_m: step,
            ..Params::default()
        };
        let err = follow_path(&robot, &path, &q0, &params).unwrap_err();
        let msg = err.to_string();
        assert!(
            matches!(
                err,
                PathError::InvalidParameter {
                    name: "step_length_m",
                    ..
                }
            ),
            "{err:?}"
        );
        assert!(
            msg.contains("at least 0.001 mm") && msg.contains(want),
            "{msg}"
        );
    }
    let params = Params {
        joint_move_step_rad: 0.0,
        ..Params::default()
    };
    let err = follow_path(&robot, &path, &q0, &params).unwrap_err();
    assert!(err.to_string().contains("deg"), "{err}");
}

/// `waypoint` with the joints a program commands for it.
fn commanded(mut waypoint: Waypoint, q: &[f64]) -> Waypoint {
    waypoint.joints = Some(q.to_vec());
    waypoint
}

#[test]
fn joint_targets_are_reached_at_the_commanded_joints_not_re_solved() {
    let robot = indy7();
    let q_a = [0.1, -0.3, -1.2, 0.2, -1.1, 0.3];
    let q_b = [0.3, -0.2, -1.0, 0.4, -0.9, 0.1];
    // Another arm configuration of the same pose: IK from q_a would find q_b's branch.
    let pose_b = robot.fk(&q_b).unwrap();
    let branches =
        robocal_pathregen::distinct_solutions(&robot, &pose_b, &Params::default(), 64, 7).unwrap();
    let far = |q: &Vec<f64>| {
        q.iter()
            .zip(&q_b)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    };
    let q_flip = branches
        .into_iter()
        .max_by(|a, b| far(a).total_cmp(&far(b)))
        .unwrap();
    assert!(far(&q_flip) > 0.5, "{q_flip:?}");
    let pose_flip = robot.fk(&q_flip).unwrap();
    assert!((pose_b.translation.vector - pose_flip.translation.vector).norm() < 1e-5);
    let path = Path::new(vec![
        Waypoint::linear(robot.fk(&q_a).unwrap()),
        commanded(Waypoint::joint(pose_flip), &q_flip),
    ]);
    let regen = follow_path(&robot, &path, &q_a, &Params::default()).unwrap();
    let end = regen.waypoint_samples[1];
    assert_eq!(regen.sample_joints(end), q_flip.as_slice());
    assert!(regen.verdict().feasible);
    // Without the commanded joints the follower picks the branch near the start.
    let solved = Path::new(vec![path.waypoints[0].clone(), Waypoint::joint(pose_flip)]);
    let regen = follow_path(&robot, &solved, &q_a, &Params::default()).unwrap();
    let end = regen.sample_joints(regen.waypoint_samples[1]);
    let off: f64 = end
        .iter()
        .zip(&q_b)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(off < 1e-3, "{end:?}");

    // A commanded first waypoint: the check starts there, whatever the start joints say.
    let mut down = pose_flip;
    down.translation.vector.z -= 0.01;
    let first = Path::new(vec![
        commanded(Waypoint::joint(pose_flip), &q_flip),
        Waypoint::linear(down),
    ]);
    let regen = follow_path(&robot, &first, &q_a, &Params::default()).unwrap();
    assert_eq!(regen.sample_joints(0), q_flip.as_slice());
    assert!(regen.verdict().feasible);
}

#[test]
fn commanded_joints_outside_the_limits_are_infeasible_not_errors() {
    let robot = indy7();
    let q_a = [0.1, -0.3, -1.2, 0.2, -1.1, 0.3];
    let upper = robot.joints()[0].limits.upper;
    for bad in [upper + 0.5, 1e300, f64::NAN, f64::INFINITY] {
        let mut q = q_a;
        q[0] = bad;
        let q_fk: Vec<f64> = q
            .iter()
            .map(|v| {
                if v.is_finite() && v.abs() < 1e4 {
                    *v
                } else {
                    0.0
                }
            })
            .collect();
        let path = Path::new(vec![
            Waypoint::linear(robot.fk(&q_a).unwrap()),
            commanded(Waypoint::joint(robot.fk(&q_fk).unwrap()), &q),
        ]);
        let regen = follow_path(&robot, &path, &q_a, &Params::default()).unwrap();
        let v = regen.verdict();
        assert!(!v.feasible, "{bad}");
        assert!(
            v.segments[0].reasons.contains(&Reason::JointLimit),
            "{bad}: {:?}",
            v.segments[0]
        );
        assert!(
            v.waypoints[1].reasons.contains(&Reason::JointLimit),
            "{bad}"
        );
        let end = regen.sample_joints(regen.waypoint_samples[1]);
        // Clamped into the limit, or (no usable value) left where it was.
        let want = if bad.is_finite() && bad < 1e4 {
            upper
        } else {
            q_a[0]
        };
        assert_eq!(end[0], want, "{bad}");
        assert_eq!(&end[1..], &q_a[1..]);
        // Also as the first waypoint, and on a linear move into a joint target.
        let first = Path::new(vec![commanded(path.waypoints[1].clone(), &q)]);
        let regen = follow_path(&robot, &first, &q_a, &Params::default()).unwrap();
        assert!(
            regen.verdict().waypoints[0]
                .reasons
                .contains(&Reason::JointLimit),
            "{bad}"
        );
        let mut linear = path.clone();
        linear.waypoints[1].move_type = robocal_pathregen::MoveType::Linear;
        let regen = follow_path(&robot, &linear, &q_a, &Params::default()).unwrap();
        assert!(!regen.verdict().feasible, "{bad}");
    }
    // The helper states the rule.
    let (q, ok) =
        robocal_pathregen::commanded_joints(&robot, &[upper + 1.0, 0.0, 0.0, 0.0, 0.0, 0.0], &q_a)
            .unwrap();
    assert!(!ok);
    assert_eq!(q[0], upper);
    assert!(
        robocal_pathregen::commanded_joints(&robot, &q_a, &q_a)
            .unwrap()
            .1
    );
    assert!(robocal_pathregen::commanded_joints(&robot, &q_a[..5], &q_a).is_err());
}

#[test]
fn samples_beyond_the_reach_bound_are_unreachable_without_iterating() {
    let robot = indy7();
    let q_a = [0.1, -0.3, -1.2, 0.2, -1.1, 0.3];
    let start = robot.fk(&q_a).unwrap();
    let bound = robot.reach_bound_m();
    let far = |y: f64| {
        let mut p = start;
        p.translation.vector = nalgebra::Vector3::new(bound + 0.5, y, 0.3);
        p
    };
    let path = Path::new(vec![
        Waypoint::linear(start),
        Waypoint::linear(far(-0.2)),
        Waypoint::linear(far(0.2)),
    ]);
    let regen = follow_path(&robot, &path, &q_a, &Params::default()).unwrap();
    let v = regen.verdict();
    assert!(!v.feasible);
    assert_eq!(
        v.segments[1].reasons,
        [Reason::Unreachable, Reason::Deviation]
    );
    let in_segment_2: Vec<_> = regen.samples.iter().filter(|s| s.segment == 2).collect();
    assert!(in_segment_2.len() >= 400, "{}", in_segment_2.len());
    for s in in_segment_2 {
        assert_eq!(
            (s.iterations, s.reachable, s.converged),
            (0, Some(false), false)
        );
    }
}

/// The branch search follows a branch only to its first infeasible segment when another
/// branch is feasible; its choice and its verdicts must be those of following every branch
/// to the end. Turning the tool 150 deg about its axis drives joint 6 (limits +-215 deg) into
/// its limit on the wrist branches that start on the wrong side.
#[test]
fn stopping_infeasible_branches_keeps_the_choice_of_following_them_all() {
    let robot = indy7();
    let q0 = [0.0, -0.3, -1.2, 0.0, -1.1, 100f64.to_radians()];
    let a = robot.fk(&q0).unwrap();
    let turn = nalgebra::UnitQuaternion::from_axis_angle(
        &nalgebra::Vector3::z_axis(),
        150f64.to_radians(),
    );
    let b = a * Isometry3::from_parts(nalgebra::Translation3::identity(), turn);
    let path = Path::new(vec![Waypoint::linear(a), Waypoint::linear(b)]);
    let params = Params::default();
    let search = regenerate_best_branch(&robot, &path, None, &params).unwrap();
    assert!(search.searched);
    let full: Vec<_> = search
        .candidates
        .iter()
        .map(|c| follow_path(&robot, &path, &c.start_joints_rad, &params).unwrap())
        .collect();
    let verdicts: Vec<_> = full.iter().map(|r| r.verdict()).collect();
    assert!(
        search
            .candidates
            .iter()
            .any(|c| c.stopped_at_waypoint.is_some()),
        "no branch was stopped: {:?}",
        search.candidates
    );
    assert!(verdicts.iter().any(|v| v.feasible));
    for (c, v) in search.candidates.iter().zip(&verdicts) {
        assert_eq!(c.feasible, v.feasible, "{c:?}");
        match c.stopped_at_waypoint {
            // Stopped: infeasible followed to the end as well.
            Some(_) => assert!(!v.feasible),
            None => {
                assert_eq!(c.within_max_deviation, v.within_max_deviation);
                assert_eq!(c.min_manipulability, v.min_manipulability);
                assert_eq!(c.max_position_deviation_m, v.max_position_deviation_m);
            }
        }
    }
    // The choice of the full comparison: feasible first, then within the deviation bound,
    // then the largest smallest W; the first of equals.
    let key = |v: &robocal_pathregen::Verdict| (v.feasible, v.within_max_deviation);
    let mut best = 0;
    for (i, v) in verdicts.iter().enumerate().skip(1) {
        let b = &verdicts[best];
        if key(v) > key(b) || (key(v) == key(b) && v.min_manipulability > b.min_manipulability) {
            best = i;
        }
    }
    assert_eq!(search.chosen_index, best);
    assert_eq!(search.chosen.verdict(), verdicts[best]);
    for r in &full {
        for (k, s) in r.samples.iter().enumerate() {
            assert_eq!(
                robocal_pathregen::sample_has_reason(s, &params, k == 0),
                !robocal_pathregen::sample_reasons(s, &params, k == 0).is_empty()
            );
        }
    }
    assert_eq!(search.chosen.joints, full[best].joints);
}
