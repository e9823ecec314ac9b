//! The step rule and `W0` live in one parameter set: a library caller who changes
//! `params.w0` changes the damping of the samples and the `W0` of the verdict together, and
//! `report.json` names the rule among the parameters.
#![allow(clippy::unwrap_used)]

use robocal::pathregen::Sample;
use robocal::prelude::*;
use robocal::{ToolAxis, check_path, report_of};

/// A wrist-singular pose of the indy7 (J5 = 0).
const Q_SINGULAR: [f64; 6] = [0.3, -0.2, -1.4, 0.4, 0.0, 0.2];

/// 80 mm along base z through the wrist-singular pose, and start joints at its first
/// waypoint, off the singularity.
fn through_the_singularity(robot: &Robot) -> (Path, Vec<f64>) {
    let p = robot.fk(&Q_SINGULAR).unwrap();
    let d = robocal::nalgebra::Vector3::new(0.0, 0.0, 0.04);
    let mut a = p;
    a.translation.vector -= d;
    let mut b = p;
    b.translation.vector += d;
    let mut q = Q_SINGULAR.to_vec();
    q[4] = 0.05;
    let back = Path::new(vec![Waypoint::linear(p), Waypoint::linear(a)]);
    let r = follow_path(robot, &back, &q, &Params::default()).unwrap();
    let start = r.sample_joints(r.samples.len() - 1).to_vec();
    (
        Path::new(vec![Waypoint::linear(a), Waypoint::linear(b)]),
        start,
    )
}

/// The samples of a check at `params`, and its `report.json` as JSON.
fn checked(
    robot: &Robot,
    path: &Path,
    start: &[f64],
    params: &Params,
) -> (Regeneration, serde_json::Value) {
    let search = check_path(
        robot,
        path,
        Some(start),
        params,
        false,
        &ToolAxis::default(),
        &robocal::progress::NoProgress,
    )
    .unwrap()
    .search;
    let report = report_of(&search, robot, Some(start));
    let json = serde_json::from_str(&report.to_json()).unwrap();
    (search.chosen, json)
}

#[test]
fn changing_w0_changes_the_damping_and_the_verdict_together() {
    let robot = builtin("indy7").unwrap();
    let (path, start) = through_the_singularity(&robot);
    let (low, _) = checked(&robot, &path, &start, &Params::default());
    let w_max = low
        .samples
        .iter()
        .map(|s| s.manipulability)
        .fold(0.0, f64::max);
    let w_min = low
        .samples
        .iter()
        .map(|s| s.manipulability)
        .fold(f64::INFINITY, f64::min);
    assert!(w_min < 0.1 * w_max, "the line passes the singularity");
    // A W0 in the middle of the path's range: some samples lie above it, some below.
    let w0 = (w_min * w_max).sqrt();
    let params = Params {
        w0,
        ..Params::default()
    };
    let (regen, json) = checked(&robot, &path, &start, &params);
    // The damping: zero where W is clearly above the new W0, positive where it is clearly
    // below (the rule damps at the iterate's W, a little off the achieved sample's W).
    let above: Vec<&Sample> = regen
        .samples
        .iter()
        .filter(|s| s.manipulability > 1.5 * w0)
        .collect();
    let below: Vec<&Sample> = regen
        .samples
        .iter()
        .filter(|s| s.manipulability < 0.5 * w0 && s.iterations > 0)
        .collect();
    assert!(!above.is_empty() && !below.is_empty());
    assert!(above.iter().all(|s| s.damping == 0.0));
    assert!(below.iter().all(|s| s.damping > 0.0));
    // The verdict: its near-singular regions are the runs below the new W0.
    let regions = regen.verdict().singular_regions;
    assert!(!regions.is_empty());
    assert!(regions.iter().all(|r| r.min_manipulability < w0));
    // With a W0 below every sample's W nothing is damped and nothing is near-singular.
    let tiny = Params {
        w0: 0.5 * w_min,
        ..Params::default()
    };
    let (undamped, _) = checked(&robot, &path, &start, &tiny);
    assert!(undamped.samples.iter().all(|s| s.damping == 0.0));
    assert!(undamped.verdict().singular_regions.is_empty());
    // report.json states the W0 that damped and judged, and the rule.
    // (report.json prints 15 significant digits.)
    let reported = json["params"]["w0"].as_f64().unwrap();
    assert!((reported - w0).abs() <= 1e-14 * w0, "{reported} vs {w0}");
    assert_eq!(json["params"]["rule"], "wdls");
    assert_eq!(json["rule"], "wdls");
}

#[test]
fn the_rule_of_the_params_is_the_rule_followed_and_reported() {
    let robot = builtin("indy7").unwrap();
    let (path, start) = through_the_singularity(&robot);
    let params = Params {
        rule: robocal::ik::StepRuleKind::DlsManip,
        ..Params::default()
    };
    let (regen, json) = checked(&robot, &path, &start, &params);
    assert_eq!(regen.rule, "dls-manip");
    assert_eq!(json["params"]["rule"], "dls-manip");
    assert_eq!(json["rule"], "dls-manip");
    // A rule that cannot drive the chain is refused through the same parameters.
    let panda = builtin("panda").unwrap();
    let q7 = [0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.7];
    let p7 = Path::new(vec![Waypoint::linear(panda.fk(&q7).unwrap())]);
    let newton = Params {
        rule: robocal::ik::StepRuleKind::Newton,
        ..Params::default()
    };
    let none = &robocal::progress::NoProgress;
    let axis = ToolAxis::default();
    assert!(check_path(&panda, &p7, Some(&q7), &newton, false, &axis, none).is_err());
}
