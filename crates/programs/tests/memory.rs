//! The lower-memory paths of a correction give the results of the plain ones: the edits kept
//! packed and written as they are merged, and `correct_taking_motions`, which lists the
//! verdicts while it takes the motions out of the program.
#![allow(clippy::unwrap_used)]

use std::collections::HashMap;
use std::path::PathBuf;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use robocal_programs::{
    CorrectionInput, CorrectionOptions, Mode, Program, Scope, correct, correct_motions,
    correct_taking_motions, load_program,
};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/programs")
        .join(name)
}

/// A small correction: a few mm and about 1 deg.
fn c_small() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.0042, -0.0031, 0.0017),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.9f64.to_radians()),
    )
}

/// The fixture programs of every dialect, with the robot their joint targets need.
const PROGRAMS: [&str; 8] = [
    "pick_place.mod",
    "robodk_deburr.mod",
    "pick_place.src",
    "weld_seam.src",
    "pick_taught.ls",
    "robodk_path.ls",
    "glue_bead.script",
    "inform/RDKWELD.JBI",
];

fn load(name: &str) -> Option<Program> {
    let path = fixture(name);
    path.exists().then(|| load_program(&path, None).unwrap())
}

#[test]
fn taking_the_motions_gives_the_verdicts_and_bytes_of_the_borrowing_correction() {
    let robot = robocal_kinematics::builtin("ur5e").unwrap();
    let frames = HashMap::new();
    let c = c_small();
    let input = CorrectionInput {
        correction: &c,
        frames: &frames,
        robot: Some(&robot),
    };
    let mut compared = 0;
    for name in PROGRAMS {
        let Some(program) = load(name) else { continue };
        for mode in Mode::ALL {
            // Strict (scope all): the same result, or the same error.
            let plain = correct(&program, mode, input);
            let mut taken = program.clone();
            let taking = correct_taking_motions(&mut taken, mode, input, None);
            match (&plain, &taking) {
                (Ok(a), Ok(b)) => {
                    assert_eq!(a, b, "{name} {mode}");
                    assert!(taken.motions.is_empty(), "{name}: the motions are taken");
                    assert_eq!(taken.frames, program.frames);
                    compared += 1;
                }
                (Err(a), Err(b)) => {
                    assert_eq!(a.to_string(), b.to_string(), "{name} {mode}");
                    assert_eq!(taken.motions, program.motions, "{name}: unchanged on error");
                }
                _ => panic!("{name} {mode}: {plain:?} against {taking:?}"),
            }
            // With options (the work object's scope): as `correct_motions`.
            let options = CorrectionOptions {
                scope: Scope::WorkObject,
                ..CorrectionOptions::default()
            };
            let plain = correct_motions(&program, mode, input, &options, &[]);
            let mut taken = program.clone();
            let taking = correct_taking_motions(&mut taken, mode, input, Some(&options));
            match (&plain, &taking) {
                (Ok(a), Ok(b)) => assert_eq!(a, b, "{name} {mode} work object"),
                (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string()),
                _ => panic!("{name} {mode}: {plain:?} against {taking:?}"),
            }
        }
    }
    assert!(compared >= 5, "only {compared} programs compared");
}

#[test]
fn a_correction_that_changes_numbers_writes_the_edits_it_reports() {
    // The packed edits are written through the same splice as `apply_edits`: every changed
    // target's printed numbers differ from the original and the rest of each file is kept.
    let robot = robocal_kinematics::builtin("ur5e").unwrap();
    let frames = HashMap::new();
    let c = c_small();
    let input = CorrectionInput {
        correction: &c,
        frames: &frames,
        robot: Some(&robot),
    };
    let program = load("glue_bead.script").unwrap();
    let out = correct(&program, Mode::Targets, input).unwrap();
    assert!(out.changed > 0);
    let original = &program.files[0].bytes;
    let written = &out.files[0].bytes;
    assert_ne!(original, written);
    // Same lines, in the same order: numbers change in place, no line is added or lost.
    assert_eq!(
        original.iter().filter(|b| **b == b'\n').count(),
        written.iter().filter(|b| **b == b'\n').count()
    );
    let identity = Isometry3::identity();
    let same = correct(
        &program,
        Mode::Targets,
        CorrectionInput {
            correction: &identity,
            ..input
        },
    )
    .unwrap();
    assert_eq!(&same.files[0].bytes, original);
}
