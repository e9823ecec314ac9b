//! `robocal.load_program` and `robocal.Program`: robot programs (URScript, KUKA KRL, ABB
//! RAPID, Fanuc LS) parsed into one model, shown as a dict and corrected byte-losslessly.

use std::collections::HashMap;

use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use robocal_programs::{Corrected, CorrectionInput, CorrectionOptions, Mode, ProgramJson, Scope};

use crate::calibrate::single_pose;
use crate::convert::ArrayIn;
use crate::error;
use crate::robot::Robot;

/// A parsed robot program: its motions, frames, tools and the source files they came from.
#[pyclass(module = "robocal", frozen)]
pub struct Program {
    inner: robocal_programs::Program,
}

/// The `program show --json` document of `p` as a Python dict.
fn show_dict<'py>(py: Python<'py>, p: &robocal_programs::Program) -> PyResult<Bound<'py, PyAny>> {
    let json =
        serde_json::to_string(&ProgramJson::new(p)).map_err(|e| error(format!("internal: {e}")))?;
    py.import("json")?.call_method1("loads", (json,))
}

#[pymethods]
impl Program {
    /// The dialect name (`urscript`, `krl`, `rapid`, `fanuc`).
    #[getter]
    fn dialect(&self) -> &'static str {
        self.inner.dialect.name()
    }

    /// The source file names, in the program's order.
    #[getter]
    fn files(&self) -> Vec<String> {
        self.inner.files.iter().map(|f| f.name.clone()).collect()
    }

    /// The parsed program as a dict: `dialect`, `files`, `motions` (each `file`, `line`,
    /// `move`, `target`, `via`, `frame`, `tool`; a target is `{"position_m",
    /// "quaternion_wxyz"}` in the motion's frame, metres, or `{"joints_rad"}`, or None),
    /// `frames`, `tools` and `not_understood`.
    fn show<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        show_dict(py, &self.inner)
    }

    /// The motions in program order, as in `show()["motions"]`.
    #[getter]
    fn motions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        show_dict(py, &self.inner)?.get_item("motions")
    }

    /// Applies the base-frame correction `correction` ((4, 4) or (6,), real = C * virtual,
    /// metres) and returns every file of the program, corrected, as a dict of file name to
    /// bytes (nothing is written). `mode="targets"` moves every target (joint targets need
    /// `robot`, they are re-solved by IK on their branch); `mode="frame"` moves only the frame
    /// declarations the targets are relative to. `frames` gives `base_from_frame` ((4, 4) or
    /// (6,)) for frames the program uses but does not declare, by the name `show()` prints.
    #[pyo3(signature = (correction, mode="targets", robot=None, frames=None, scope="work-object", work_object=None))]
    #[allow(clippy::too_many_arguments)]
    fn correct<'py>(
        &self,
        py: Python<'py>,
        correction: ArrayIn<'py>,
        mode: &str,
        robot: Option<&Robot>,
        frames: Option<&Bound<'py, PyDict>>,
        scope: &str,
        work_object: Option<String>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let out = self.corrected(py, &correction, mode, robot, frames, scope, work_object)?;
        files_dict(py, &out)
    }

    /// As `correct`, returning also one verdict per motion: a dict with `files` (file name to
    /// bytes), `motions` (file order: `line`, `file`, `name`, `frame`, `kind`, `verdict` one of
    /// `corrected`, `corrected_through_frame`, `left_as_is`, `not_corrected`, and `reason`),
    /// `verdict_counts`, `fully_corrected` and `work_object`.
    #[pyo3(signature = (correction, mode="targets", robot=None, frames=None, scope="work-object", work_object=None))]
    #[allow(clippy::too_many_arguments)]
    fn correct_motions<'py>(
        &self,
        py: Python<'py>,
        correction: ArrayIn<'py>,
        mode: &str,
        robot: Option<&Robot>,
        frames: Option<&Bound<'py, PyDict>>,
        scope: &str,
        work_object: Option<String>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let out = self.corrected(py, &correction, mode, robot, frames, scope, work_object)?;
        let doc = json_dict(py, &robocal::program::verdicts_json(&out))?;
        doc.cast::<PyDict>()?
            .set_item("files", files_dict(py, &out)?)?;
        Ok(doc)
    }

    /// Calibrates the program through the same entry point as `robocal calibrate`: registers
    /// the real work object from `base_pts` / `object_pts` ((n, 3), metres; robot base frame
    /// and work-object frame), corrects the program's motions in scope (`scope`,
    /// `work_object` as for `correct`), checks the corrected path with `robot` (its tool is
    /// the program's own when `robot` has none), writes the program, reads it back and checks
    /// it again as written. `base_from_virtual` ((4, 4) or (6,)) is the CAD work object in the
    /// robot base frame; it must equal the program's declaration of the work-object frame.
    /// Returns a dict: `report` (the report.json document, with `program` verdicts and
    /// `written_program`), `files` (file name to bytes; empty when the written program's own
    /// check disagrees with the first) and `runnable_as_written` (bool).
    #[pyo3(signature = (robot, base_pts, object_pts, base_from_virtual, *, start_q=None, mode="targets", scope="work-object", work_object=None, frames=None, tool_given=false))]
    #[allow(clippy::too_many_arguments)]
    fn calibrate<'py>(
        &self,
        py: Python<'py>,
        robot: &Robot,
        base_pts: ArrayIn<'py>,
        object_pts: ArrayIn<'py>,
        base_from_virtual: ArrayIn<'py>,
        start_q: Option<ArrayIn<'py>>,
        mode: &str,
        scope: &str,
        work_object: Option<String>,
        frames: Option<&Bound<'py, PyDict>>,
        tool_given: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let rs = robot.inner();
        let pairs = crate::calibrate::point_pairs(&base_pts, &object_pts)?;
        let bfv = single_pose(&base_from_virtual, "base_from_virtual")?;
        let start = match &start_q {
            Some(q) => Some(crate::robot::single_joints(q, rs.n_joints(), "start_q")?),
            None => None,
        };
        let mode = parse_mode(mode)?;
        let correction = correction_options(scope, work_object)?;
        let named = frame_map(frames)?;
        let cell = robocal::Cell::new(rs.clone(), bfv);
        let options = robocal::CalibrateOptions {
            start_joints: start,
            ..robocal::CalibrateOptions::default()
        };
        let input = robocal::ProgramInput {
            program: &self.inner,
            frames: &named,
            mode,
            correction: &correction,
            tool_from: tool_given.then_some("the robot's tool"),
        };
        let result = py
            .detach(|| {
                robocal::calibrate_program(
                    &cell,
                    &pairs,
                    input,
                    &options,
                    &robocal::progress::NoProgress,
                )
            })
            .map_err(error)?;
        let mut report = result.calibration.report.clone();
        report
            .extra
            .insert("program".into(), result.verdicts_json());
        let feasible = matches!(
            result.written.verdict,
            robocal::VerdictClass::Feasible | robocal::VerdictClass::Regenerated
        );
        let doc = PyDict::new(py);
        doc.set_item(
            "report",
            json_dict(
                py,
                &serde_json::to_value(&report).map_err(|e| error(format!("internal: {e}")))?,
            )?,
        )?;
        let files = if result.written.agrees {
            files_dict(py, &result.corrected)?
        } else {
            PyDict::new(py)
        };
        doc.set_item("files", files)?;
        doc.set_item("runnable_as_written", result.written.agrees && feasible)?;
        Ok(doc.into_any())
    }

    fn __repr__(&self) -> String {
        format!(
            "Program(dialect={:?}, files={:?}, motions={})",
            self.inner.dialect.name(),
            self.files(),
            self.inner.motions.len()
        )
    }
}

impl Program {
    /// The correction of `correct` / `correct_motions`.
    #[allow(clippy::too_many_arguments)]
    fn corrected<'py>(
        &self,
        py: Python<'py>,
        correction: &ArrayIn<'py>,
        mode: &str,
        robot: Option<&Robot>,
        frames: Option<&Bound<'py, PyDict>>,
        scope: &str,
        work_object: Option<String>,
    ) -> PyResult<Corrected> {
        let c = single_pose(correction, "correction")?;
        let mode = parse_mode(mode)?;
        let options = correction_options(scope, work_object)?;
        let named = frame_map(frames)?;
        let rs = robot.map(|r| r.inner());
        py.detach(|| {
            let input = CorrectionInput {
                correction: &c,
                frames: &named,
                robot: rs,
            };
            if options.scope == Scope::All {
                // Every motion, strictly: an undefined frame or a joint target without a
                // robot is an error, as in `program transform --scope all`.
                robocal_programs::correct(&self.inner, mode, input)
            } else {
                robocal_programs::correct_motions(&self.inner, mode, input, &options, &[])
            }
        })
        .map_err(error)
    }
}

fn parse_mode(mode: &str) -> PyResult<Mode> {
    mode.parse().map_err(|_| {
        error(format!(
            "mode: unknown mode '{mode}' (known: targets, frame)"
        ))
    })
}

/// `scope` ("work-object" or "all") and `work_object` as correction options; with scope
/// "all" every motion moves and a frame without a value or a joint target without a robot is
/// an error, as in `robocal program transform --scope all`.
fn correction_options(scope: &str, work_object: Option<String>) -> PyResult<CorrectionOptions> {
    let scope: Scope = scope.parse().map_err(|_| {
        error(format!(
            "scope: unknown scope '{scope}' (known: work-object, all)"
        ))
    })?;
    Ok(CorrectionOptions {
        scope,
        work_object,
        prefer_given: false,
    })
}

/// `frames` (name to (4, 4) or (6,) `base_from_frame`) as a map.
fn frame_map(
    frames: Option<&Bound<'_, PyDict>>,
) -> PyResult<HashMap<String, nalgebra::Isometry3<f64>>> {
    let mut named = HashMap::new();
    if let Some(f) = frames {
        for (k, v) in f.iter() {
            let name: String = k
                .extract()
                .map_err(|_| error("frames: keys must be frame names (str)"))?;
            let arr: ArrayIn<'_> = v
                .extract()
                .map_err(|_| error(format!("frames['{name}']: expected a (4, 4) or (6,) array")))?;
            let pose = single_pose(&arr, &format!("frames['{name}']"))?;
            named.insert(name, pose);
        }
    }
    Ok(named)
}

/// Every file of a corrected program, file name to bytes.
fn files_dict<'py>(py: Python<'py>, out: &Corrected) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for f in &out.files {
        d.set_item(&f.file_name, PyBytes::new(py, &f.bytes))?;
    }
    Ok(d)
}

/// A JSON value as the Python object `json.loads` makes of it.
fn json_dict<'py>(py: Python<'py>, value: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).map_err(|e| error(format!("internal: {e}")))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// Loads the robot program at `path` (a URScript `.script`, KUKA `.src` with its `.dat`, ABB
/// RAPID `.mod`, Fanuc `.ls`); the dialect is chosen from the file (extension, then content)
/// unless `dialect` names it.
#[pyfunction]
#[pyo3(signature = (path, dialect=None))]
pub fn load_program(path: std::path::PathBuf, dialect: Option<&str>) -> PyResult<Program> {
    // The name is turned into the dialect here, once, with the library's error (which lists
    // the known names).
    let dialect = dialect
        .map(str::parse::<robocal_programs::DialectRef>)
        .transpose()
        .map_err(error)?;
    let inner = robocal_programs::load_program(&path, dialect).map_err(error)?;
    Ok(Program { inner })
}
