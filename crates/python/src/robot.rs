//! `robocal.Robot`: a serial-chain model with FK, Jacobian, manipulability and IK.

use std::path::PathBuf;
use std::sync::Mutex;

use nalgebra::{Isometry3, IsometryMatrix3, Matrix6xX};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use robocal_kinematics::{
    BUILTIN_ROBOTS, DhConvention, DhJoint, JointKind, JointLimits, Manipulability, ModelSource,
    Robot as RsRobot, builtin, robot_from_file, robot_from_urdf_str,
};

use crate::convert::{self, ArrayIn, homogeneous_entry, shape_str};
use crate::error;
use crate::ik::{self, IkResult, SolverCache, SolverOptions};

/// Largest model file read (URDF or TOML), bytes.
const MAX_MODEL_BYTES: u64 = 64 << 20;

/// The names `Robot.builtin` accepts.
#[pyfunction]
pub fn builtin_robots() -> Vec<&'static str> {
    BUILTIN_ROBOTS.iter().map(|(n, _)| *n).collect()
}

/// A serial manipulator: joints with limits, base (world from base) and tool (flange to TCP)
/// transforms. Every pose it returns is the TCP in the world frame, in metres; joint values are
/// radians (metres for prismatic joints).
#[pyclass(module = "robocal", name = "Robot", frozen)]
pub struct Robot {
    pub(crate) inner: RsRobot,
    pub(crate) cache: Mutex<SolverCache>,
}

impl Robot {
    /// Wraps a library robot.
    pub fn new(inner: RsRobot) -> Robot {
        Robot {
            inner,
            cache: Mutex::new(SolverCache::default()),
        }
    }

    /// The library robot.
    pub fn inner(&self) -> &RsRobot {
        &self.inner
    }
}

fn read_model(path: &PathBuf) -> PyResult<String> {
    let meta = std::fs::metadata(path)
        .map_err(|e| error(format!("cannot read {}: {e}", path.display())))?;
    if meta.len() > MAX_MODEL_BYTES {
        return Err(error(format!(
            "{}: {} bytes, larger than the {MAX_MODEL_BYTES} bytes a model file may have",
            path.display(),
            meta.len()
        )));
    }
    std::fs::read_to_string(path).map_err(|e| error(format!("cannot read {}: {e}", path.display())))
}

fn pose_arg(a: Option<ArrayIn<'_>>, what: &str) -> PyResult<Option<Isometry3<f64>>> {
    let Some(a) = a else { return Ok(None) };
    let view = a.as_array();
    let p = convert::poses(&view, what)?;
    if !p.single {
        return Err(error(format!(
            "{what}: expected one pose, (4, 4) or (6,), got {}",
            shape_str(view.shape())
        )));
    }
    Ok(p.poses.into_iter().next())
}

/// `limits` of a DH robot: (n, 2), lower and upper per joint (rad or m).
fn limits_arg(limits: Option<&ArrayIn<'_>>, n: usize) -> PyResult<Option<Vec<(f64, f64)>>> {
    let Some(l) = limits else { return Ok(None) };
    let l = l.as_array();
    match l.shape() {
        [m, 2] if *m == n => Ok(Some((0..n).map(|i| (l[[i, 0]], l[[i, 1]])).collect())),
        shape => Err(error(format!(
            "limits: expected shape ({n}, 2) (lower, upper per joint, rad or m), got {}",
            shape_str(shape)
        ))),
    }
}

/// `kinds` of a DH robot: one letter per joint, R revolute or P prismatic (default all
/// revolute).
fn kinds_arg(kinds: Option<&str>, n: usize) -> PyResult<Vec<JointKind>> {
    let Some(k) = kinds else {
        return Ok(vec![JointKind::Revolute; n]);
    };
    if k.chars().count() != n {
        return Err(error(format!(
            "kinds: expected {n} letters (R revolute, P prismatic), got '{k}'"
        )));
    }
    k.chars()
        .enumerate()
        .map(|(i, c)| match c {
            'R' | 'r' => Ok(JointKind::Revolute),
            'P' | 'p' => Ok(JointKind::Prismatic),
            other => Err(error(format!(
                "kinds[{i}]: '{other}' is neither R (revolute) nor P (prismatic)"
            ))),
        })
        .collect()
}

/// A robot from a DH table (n, 4): `a, alpha, d, theta` per joint (m, rad, m, rad), with
/// optional limits, joint kinds and names, base and tool.
#[allow(clippy::too_many_arguments)]
fn dh_robot(
    convention: DhConvention,
    table: ArrayIn<'_>,
    name: &str,
    limits: Option<ArrayIn<'_>>,
    kinds: Option<&str>,
    joint_names: Option<Vec<String>>,
    base: Option<ArrayIn<'_>>,
    tool: Option<ArrayIn<'_>>,
) -> PyResult<Robot> {
    let t = table.as_array();
    let n = match t.shape() {
        [n, 4] if *n > 0 => *n,
        shape => {
            return Err(error(format!(
                "table: expected shape (n, 4) with columns a, alpha, d, theta (m, rad, m, rad), got {}",
                shape_str(shape)
            )));
        }
    };
    let lim = limits_arg(limits.as_ref(), n)?;
    let kinds = kinds_arg(kinds, n)?;
    if let Some(names) = &joint_names
        && names.len() != n
    {
        return Err(error(format!(
            "joint_names: expected {n} names, got {}",
            names.len()
        )));
    }
    let rows = (0..n)
        .map(|i| DhJoint {
            name: joint_names
                .as_ref()
                .map_or_else(|| format!("joint{}", i + 1), |v| v[i].clone()),
            kind: kinds[i],
            a: t[[i, 0]],
            alpha: t[[i, 1]],
            d: t[[i, 2]],
            theta: t[[i, 3]],
            limits: lim
                .as_ref()
                .map_or(JointLimits::UNLIMITED, |l| JointLimits::new(l[i].0, l[i].1)),
        })
        .collect();
    let mut robot = RsRobot::from_dh(name, convention, rows).map_err(error)?;
    if let Some(b) = pose_arg(base, "base")? {
        robot = robot.with_base(b).map_err(error)?;
    }
    if let Some(tl) = pose_arg(tool, "tool")? {
        robot = robot.with_tool(tl).map_err(error)?;
    }
    Ok(Robot::new(robot))
}

fn matrix6x_to_py<'py>(py: Python<'py>, j: &Matrix6xX<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((6, j.ncols()), |(r, c)| j[(r, c)]).into_pyarray(py)
}

fn kind_name(k: JointKind) -> &'static str {
    match k {
        JointKind::Revolute => "revolute",
        JointKind::Prismatic => "prismatic",
    }
}

#[pymethods]
impl Robot {
    /// A built-in robot by name (see `robocal.builtin_robots()`): indy7, ur5e, puma560, panda.
    #[staticmethod]
    fn builtin(name: &str) -> PyResult<Robot> {
        Ok(Robot::new(builtin(name).map_err(error)?))
    }

    /// The chain from `base_link` to `tip_link` of a URDF file (None: the root link and the
    /// only leaf link).
    #[staticmethod]
    #[pyo3(signature = (path, base_link=None, tip_link=None))]
    fn from_urdf(
        path: PathBuf,
        base_link: Option<&str>,
        tip_link: Option<&str>,
    ) -> PyResult<Robot> {
        let text = read_model(&path)?;
        robot_from_urdf_str(&text, base_link, tip_link)
            .map(Robot::new)
            .map_err(|e| error(format!("{}: {e}", path.display())))
    }

    /// Like `from_urdf`, from the URDF document's text.
    #[staticmethod]
    #[pyo3(signature = (text, base_link=None, tip_link=None))]
    fn from_urdf_string(
        text: &str,
        base_link: Option<&str>,
        tip_link: Option<&str>,
    ) -> PyResult<Robot> {
        robot_from_urdf_str(text, base_link, tip_link)
            .map(Robot::new)
            .map_err(error)
    }

    /// A model file: robocal's TOML DH format (`.toml`) or a URDF (`.urdf`, root to the only
    /// leaf).
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Robot> {
        robot_from_file(&path).map(Robot::new).map_err(error)
    }

    /// A standard (distal) DH table: `table` is (n, 4) with columns a, alpha, d, theta (m, rad,
    /// m, rad; theta and d are the offsets added to revolute and prismatic joint values).
    /// `limits` (n, 2) lower/upper (default unlimited), `kinds` a string of R/P (default all
    /// revolute), `base` world-from-base and `tool` flange-to-TCP as (4, 4) or xyz+rpy (6,).
    #[staticmethod]
    #[pyo3(signature = (table, name="dh-robot", limits=None, kinds=None, joint_names=None, base=None, tool=None))]
    #[allow(clippy::too_many_arguments)]
    fn from_dh(
        table: ArrayIn<'_>,
        name: &str,
        limits: Option<ArrayIn<'_>>,
        kinds: Option<&str>,
        joint_names: Option<Vec<String>>,
        base: Option<ArrayIn<'_>>,
        tool: Option<ArrayIn<'_>>,
    ) -> PyResult<Robot> {
        dh_robot(
            DhConvention::StandardDh,
            table,
            name,
            limits,
            kinds,
            joint_names,
            base,
            tool,
        )
    }

    /// A modified (Craig, proximal) DH table: row i holds a_{i-1}, alpha_{i-1}, d_i, theta_i
    /// (m, rad, m, rad). Other arguments as `from_dh`.
    #[staticmethod]
    #[pyo3(signature = (table, name="mdh-robot", limits=None, kinds=None, joint_names=None, base=None, tool=None))]
    #[allow(clippy::too_many_arguments)]
    fn from_mdh(
        table: ArrayIn<'_>,
        name: &str,
        limits: Option<ArrayIn<'_>>,
        kinds: Option<&str>,
        joint_names: Option<Vec<String>>,
        base: Option<ArrayIn<'_>>,
        tool: Option<ArrayIn<'_>>,
    ) -> PyResult<Robot> {
        dh_robot(
            DhConvention::ModifiedDh,
            table,
            name,
            limits,
            kinds,
            joint_names,
            base,
            tool,
        )
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.inner.n_joints()
    }

    /// Model name.
    #[getter]
    fn name(&self) -> &str {
        self.inner.name()
    }

    /// Joint names, base to tip.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.inner.joint_names().map(str::to_string).collect()
    }

    /// `revolute` or `prismatic` per joint.
    #[getter]
    fn joint_kinds(&self) -> Vec<&'static str> {
        self.inner
            .joints()
            .iter()
            .map(|j| kind_name(j.kind))
            .collect()
    }

    /// Joint limits as a (dof, 2) array of lower, upper (rad or m; +-inf when unlimited).
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let l: Vec<&JointLimits> = self.inner.limits().collect();
        Array2::from_shape_fn(
            (l.len(), 2),
            |(i, c)| if c == 0 { l[i].lower } else { l[i].upper },
        )
        .into_pyarray(py)
    }

    /// Lower joint limits, (dof,).
    #[getter]
    fn lower<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        Array1::from_iter(self.inner.limits().map(|l| l.lower)).into_pyarray(py)
    }

    /// Upper joint limits, (dof,).
    #[getter]
    fn upper<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        Array1::from_iter(self.inner.limits().map(|l| l.upper)).into_pyarray(py)
    }

    /// World-from-base transform, (4, 4).
    #[getter]
    fn base<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::matrix4_to_py(py, &self.inner.base().to_homogeneous())
    }

    /// Flange-to-TCP transform, (4, 4).
    #[getter]
    fn tool<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::matrix4_to_py(py, &self.inner.tool().to_homogeneous())
    }

    /// Where the model came from: `dh`, `mdh`, `urdf:<base>-><tip>` or `chain`.
    #[getter]
    fn source(&self) -> String {
        match self.inner.source() {
            ModelSource::Dh(DhConvention::StandardDh) => "dh".into(),
            ModelSource::Dh(DhConvention::ModifiedDh) => "mdh".into(),
            ModelSource::Urdf {
                base_link,
                tip_link,
            } => format!("urdf:{base_link}->{tip_link}"),
            ModelSource::Chain => "chain".into(),
        }
    }

    /// TCP pose in the world frame: q (dof,) gives a (4, 4) homogeneous matrix in metres,
    /// q (n, dof) gives (n, 4, 4).
    fn fk<'py>(&self, py: Python<'py>, q: ArrayIn<'py>) -> PyResult<Bound<'py, PyAny>> {
        let dof = self.inner.n_joints();
        let view = q.as_array();
        if view.ndim() == 1 && view.len() == dof {
            // Single call: no intermediate vector when the array is contiguous.
            let iso = match view.as_slice() {
                Some(s) => self.inner.fk_matrix(s),
                None => self
                    .inner
                    .fk_matrix(&view.iter().copied().collect::<Vec<_>>()),
            }
            .map_err(|e| error(format!("q: {e}")))?;
            return Ok(
                Array2::from_shape_fn((4, 4), |(r, c)| homogeneous_entry(&iso, r, c))
                    .into_pyarray(py)
                    .into_any(),
            );
        }
        let (flat, n, _) = convert::joint_rows(&view, dof, "q")?;
        let robot = &self.inner;
        let out = py.detach(|| -> Result<Vec<IsometryMatrix3<f64>>, String> {
            flat.chunks_exact(dof)
                .enumerate()
                .map(|(i, row)| robot.fk_matrix(row).map_err(|e| format!("q[{i}]: {e}")))
                .collect()
        });
        let isos = out.map_err(error)?;
        debug_assert_eq!(isos.len(), n);
        Ok(convert::isometries_to_py(py, &isos).into_any())
    }

    /// Poses of every link frame (world frame, metres) at q (dof,): (k, 4, 4), base to TCP, as
    /// the library's `link_frames` lists them.
    fn link_frames<'py>(&self, py: Python<'py>, q: ArrayIn<'py>) -> PyResult<Bound<'py, PyAny>> {
        let q = single_joints(&q, self.inner.n_joints(), "q")?;
        let frames = self
            .inner
            .link_frames(&q)
            .map_err(|e| error(format!("q: {e}")))?;
        let arr = Array3::from_shape_fn((frames.len(), 4, 4), |(i, r, c)| {
            frames[i].to_homogeneous()[(r, c)]
        });
        Ok(arr.into_pyarray(py).into_any())
    }

    /// The geometric Jacobian at the TCP, (6, dof): rows [v; omega] (linear velocity first, m/s
    /// and rad/s per unit joint speed). `frame="world"` (default) or `"tool"` (the TCP frame).
    #[pyo3(signature = (q, frame="world"))]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: ArrayIn<'py>,
        frame: &str,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = single_joints(&q, self.inner.n_joints(), "q")?;
        let j = match frame {
            "world" => self.inner.jacobian(&q),
            "tool" => self.inner.jacobian_tool(&q),
            other => {
                return Err(error(format!(
                    "frame: unknown frame '{other}' (expected world or tool)"
                )));
            }
        }
        .map_err(|e| error(format!("q: {e}")))?;
        Ok(matrix6x_to_py(py, &j))
    }

    /// Yoshikawa manipulability `W = sqrt(det(J J^T))` (product of the Jacobian's singular
    /// values): a float for q (dof,), an (n,) array for q (n, dof).
    fn manipulability<'py>(&self, py: Python<'py>, q: ArrayIn<'py>) -> PyResult<Bound<'py, PyAny>> {
        let dof = self.inner.n_joints();
        let (flat, _, single) = convert::joint_rows(&q.as_array(), dof, "q")?;
        let robot = &self.inner;
        let w = py
            .detach(|| -> Result<Vec<f64>, String> {
                flat.chunks_exact(dof)
                    .enumerate()
                    .map(|(i, row)| {
                        robot.yoshikawa(row).map_err(|e| {
                            if single {
                                format!("q: {e}")
                            } else {
                                format!("q[{i}]: {e}")
                            }
                        })
                    })
                    .collect()
            })
            .map_err(error)?;
        if single {
            Ok(w[0].into_pyobject(py)?.into_any())
        } else {
            Ok(PyArray1::from_vec(py, w).into_any())
        }
    }

    /// All manipulability measures at q (dof,) as a dict: `yoshikawa`, `singular_values`
    /// (descending), `min_singular_value`, `condition_number`, `translational`, `rotational`,
    /// `ellipsoid_axes` (6, k: column k is sigma_k u_k).
    fn manipulability_measures<'py>(
        &self,
        py: Python<'py>,
        q: ArrayIn<'py>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let q = single_joints(&q, self.inner.n_joints(), "q")?;
        let m: Manipulability = self
            .inner
            .manipulability(&q)
            .map_err(|e| error(format!("q: {e}")))?;
        let d = PyDict::new(py);
        d.set_item("yoshikawa", m.yoshikawa)?;
        d.set_item(
            "singular_values",
            PyArray1::from_slice(py, m.singular_values()),
        )?;
        d.set_item("min_singular_value", m.min_singular_value)?;
        d.set_item("condition_number", m.condition_number)?;
        d.set_item("translational", m.translational)?;
        d.set_item("rotational", m.rotational)?;
        let axes = Array2::from_shape_fn((6, m.count), |(r, c)| m.ellipsoid_axes[(r, c)]);
        d.set_item("ellipsoid_axes", axes.into_pyarray(py))?;
        Ok(d)
    }

    /// Whether every joint value of q (dof,) is within its limits.
    fn within_limits(&self, q: ArrayIn<'_>) -> PyResult<bool> {
        let q = single_joints(&q, self.inner.n_joints(), "q")?;
        Ok(self.inner.within_limits(&q))
    }

    /// Inverse kinematics for one or many TCP targets (world frame, metres).
    ///
    /// `targets`: (4, 4), (6,) x,y,z,roll,pitch,yaw (rad; R = Rz(yaw) Ry(pitch) Rx(roll)),
    /// (n, 4, 4) or (n, 6). `seeds`: None, (dof,) (used for every target) or (n, dof).
    /// `solver`: one of `robocal.solver_names()` (default `global`: random restarts around
    /// Levenberg-Marquardt). `tol` sets both tolerances at once. Batches release the GIL and
    /// are solved in parallel (`parallel=False`: on the calling thread); each row's result
    /// depends only on its own target and seed.
    #[pyo3(signature = (targets, seeds=None, *, solver="global", tol=None, position_tolerance_m=1e-6, rotation_tolerance_rad=1e-6, max_iterations=None, max_attempts=None, parallel=true))]
    #[allow(clippy::too_many_arguments)]
    fn ik<'py>(
        &self,
        py: Python<'py>,
        targets: ArrayIn<'py>,
        seeds: Option<ArrayIn<'py>>,
        solver: &str,
        tol: Option<f64>,
        position_tolerance_m: f64,
        rotation_tolerance_rad: f64,
        max_iterations: Option<usize>,
        max_attempts: Option<usize>,
        parallel: bool,
    ) -> PyResult<IkResult> {
        let options = SolverOptions {
            position_tolerance_m: tol.unwrap_or(position_tolerance_m),
            rotation_tolerance_rad: tol.unwrap_or(rotation_tolerance_rad),
            max_iterations,
            max_attempts,
        };
        ik::solve(
            self,
            py,
            &targets,
            seeds.as_ref(),
            solver,
            options,
            parallel,
        )
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot(name={:?}, dof={}, source={:?})",
            self.inner.name(),
            self.inner.n_joints(),
            self.source()
        )
    }
}

/// One joint vector of shape (dof,).
pub(crate) fn single_joints(q: &ArrayIn<'_>, dof: usize, what: &str) -> PyResult<Vec<f64>> {
    let view = q.as_array();
    match view.shape() {
        [d] if *d == dof => Ok(view.iter().copied().collect()),
        shape => Err(error(format!(
            "{what}: expected shape ({dof},) for this {dof}-joint robot, got {}",
            shape_str(shape)
        ))),
    }
}
