//! The error bars of a calibration and the warnings for plausible mistakes, on the UR5e
//! glue-bead example: each mistake, made on purpose, draws its warning (with cause and fix),
//! and the example as it is draws none.
#![allow(clippy::unwrap_used)]

use robocal::io::{CellSpec, CsvOptions, PointPairs, parse_pairs_csv, parse_path_csv};
use robocal::kinematics::pose::LengthUnit;
use robocal::prelude::*;
use robocal::uncertainty::{Assessment, preflight};
use robocal::{CalibrateOptions, Cell, PathFrame, calibrate};

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/ur5e-glue-bead");

fn read(name: &str) -> String {
    std::fs::read_to_string(format!("{DIR}/{name}")).unwrap()
}

fn cell(extra: &str) -> Cell {
    let text = format!("{}{extra}", read("cell.toml"));
    let spec = CellSpec::parse(&text, "cell.toml").unwrap();
    Cell::from_spec(&spec, builtin("ur5e").unwrap(), "cell.toml").unwrap()
}

fn pairs(unit: LengthUnit) -> PointPairs {
    parse_pairs_csv(&read("pairs.csv"), unit, "pairs.csv").unwrap()
}

fn path() -> Path {
    parse_path_csv(&read("path.csv"), &CsvOptions::default()).unwrap()
}

fn warnings_of(cell: &Cell, pairs: &PointPairs, path: &Path) -> Assessment {
    preflight(cell, pairs, path, &CalibrateOptions::default()).unwrap()
}

#[test]
fn the_example_as_it_is_draws_no_warning_and_has_a_bound_per_waypoint() {
    let (cell, pairs, path) = (cell(""), pairs(LengthUnit::Mm), path());
    let a = warnings_of(&cell, &pairs, &path);
    assert!(a.warnings.is_empty(), "{:?}", a.warnings);
    let u = a.uncertainty.unwrap();
    assert_eq!(u.waypoints.len(), path.len());
    for b in &u.waypoints {
        // 8 points at 0.03 mm of noise: bounds of a few hundredths of a millimetre.
        assert!(b.position_95_m > 1e-6 && b.position_95_m < 2e-4, "{b:?}");
    }
    let c = calibrate(&cell, &pairs, &path, &CalibrateOptions::default()).unwrap();
    let doc: serde_json::Value = serde_json::from_str(&c.report.to_json()).unwrap();
    assert_eq!(doc["schema_version"], 3);
    let w = &doc["waypoints"][0];
    assert!(w["uncertainty_95_m"].as_f64().unwrap() > 0.0, "{w}");
    assert!(w["uncertainty_95_rad"].as_f64().unwrap() > 0.0, "{w}");
    assert!(w["extrapolated"].is_boolean(), "{w}");
    let cov = doc["uncertainty"]["covariance"].as_array().unwrap();
    assert_eq!(cov.len(), 6);
    assert!(cov.iter().all(|r| r.as_array().unwrap().len() == 6));
    assert_eq!(doc["uncertainty"]["sigma_source"], "residuals");
    let worst = doc["uncertainty"]["worst_waypoint"].as_u64().unwrap() as usize;
    let max = doc["waypoints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["uncertainty_95_m"].as_f64().unwrap())
        .fold(0.0, f64::max);
    assert_eq!(
        doc["waypoints"][worst]["uncertainty_95_m"]
            .as_f64()
            .unwrap(),
        max
    );
    let text = robocal::uncertainty::summary(&c.assessment, &|w| format!("point {}", w + 1));
    assert!(
        text.contains(&format!("worst target: point {}", worst + 1)),
        "{text}"
    );
}

#[test]
fn points_in_metres_read_as_millimetres_are_said() {
    // The same numbers divided by 1000 and read as mm: a point set 1000 times too small.
    let mut p = pairs(LengthUnit::Mm);
    for q in p.base.iter_mut().chain(p.object.iter_mut()) {
        *q /= 1000.0;
    }
    let a = warnings_of(&cell(""), &p, &path());
    assert!(
        a.warnings
            .iter()
            .any(|w| w.contains("in metres but read as millimetres") && w.contains("Fix:")),
        "{:?}",
        a.warnings
    );
}

#[test]
fn swapped_base_and_object_columns_are_said() {
    let mut p = pairs(LengthUnit::Mm);
    std::mem::swap(&mut p.base, &mut p.object);
    let a = warnings_of(&cell(""), &p, &path());
    assert!(
        a.warnings
            .iter()
            .any(|w| w.contains("columns of the pairs file are swapped")),
        "{:?}",
        a.warnings
    );
}

#[test]
fn a_path_in_the_other_frame_is_said() {
    // The example's path is in the base frame; declared as an object-frame path it is placed
    // by base_from_object a second time, far from the plate.
    let mut c = cell("");
    c.path_frame = PathFrame::Object;
    let a = warnings_of(&c, &pairs(LengthUnit::Mm), &path());
    assert!(
        a.warnings
            .iter()
            .any(|w| w.contains("the path is in the base frame") && w.contains("--path-frame base")),
        "{:?}",
        a.warnings
    );
}

#[test]
fn a_residual_too_large_for_the_stated_sigma_is_said() {
    // The example's noise is 0.03 mm; a stated 0.001 mm is contradicted by the residuals.
    let text = read("cell.toml").replace(
        "[registration]\n",
        "[registration]\nmeasurement_sigma_mm = 0.001\n",
    );
    let spec = CellSpec::parse(&text, "cell.toml").unwrap();
    let c = Cell::from_spec(&spec, builtin("ur5e").unwrap(), "cell.toml").unwrap();
    assert_eq!(c.measurement_sigma_m, Some(1e-6));
    let a = warnings_of(&c, &pairs(LengthUnit::Mm), &path());
    assert!(
        a.warnings
            .iter()
            .any(|w| w.contains("too large for the stated measurement sigma 0.0010 mm")),
        "{:?}",
        a.warnings
    );
    // The right sigma draws nothing and is used.
    let text = read("cell.toml").replace(
        "[registration]\n",
        "[registration]\nmeasurement_sigma_mm = 0.03\n",
    );
    let spec = CellSpec::parse(&text, "cell.toml").unwrap();
    let c = Cell::from_spec(&spec, builtin("ur5e").unwrap(), "cell.toml").unwrap();
    let a = warnings_of(&c, &pairs(LengthUnit::Mm), &path());
    assert!(a.warnings.is_empty(), "{:?}", a.warnings);
    assert_eq!(a.uncertainty.unwrap().frame.sigma_m(), 3e-5);
    // A bad sigma is an error naming the field.
    let text = read("cell.toml").replace(
        "[registration]\n",
        "[registration]\nmeasurement_sigma_mm = -1\n",
    );
    let err = CellSpec::parse(&text, "cell.toml").unwrap_err().to_string();
    assert!(err.contains("registration.measurement_sigma_mm"), "{err}");
}
