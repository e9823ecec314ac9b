//! `Robot.ik`: single and batch inverse kinematics, and the one place solvers are built.
//!
//! A single target is solved on the calling thread with a solver cached in the `Robot` (built
//! again only when the solver name or options change), so a call costs the solve plus the
//! conversions. A batch releases the GIL; with `parallel=True` and enough rows it is split into
//! chunks solved on rayon's thread pool, one solver per chunk. Every solver in the library
//! is deterministic per solve (the global solver restarts its RNG from a fixed seed for each
//! target), so the rows' results do not depend on the chunking.

use nalgebra::Isometry3;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use rayon::prelude::*;
use robocal_ik::{IkError, IkSolver, SolverKind};
use robocal_kinematics::Robot as RsRobot;

use crate::convert::{self, ArrayIn, shape_str};
use crate::error;
use crate::robot::Robot;

/// Tolerances and budgets of a solve; `None` keeps the library's default for the solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverOptions {
    /// Position tolerance, m.
    pub position_tolerance_m: f64,
    /// Rotation tolerance, rad.
    pub rotation_tolerance_rad: f64,
    /// Iterations per attempt.
    pub max_iterations: Option<usize>,
    /// Attempts of a global solver (ignored by single-attempt solvers).
    pub max_attempts: Option<usize>,
}

/// A boxed solver of any kind.
pub type DynSolver = Box<dyn IkSolver + Send>;

/// Builds the solver `name` for `robot`: the only place the binding constructs solvers.
///
/// # Errors
/// Unknown name, invalid options, or a rule that cannot drive the robot.
pub fn make_solver(name: &str, robot: &RsRobot, o: &SolverOptions) -> Result<DynSolver, IkError> {
    let kind: SolverKind = name.parse()?;
    let mut config = kind.default_config();
    config.local.position_tolerance_m = o.position_tolerance_m;
    config.local.rotation_tolerance_rad = o.rotation_tolerance_rad;
    if let Some(n) = o.max_iterations {
        config.local.max_iterations = n;
    }
    if let Some(n) = o.max_attempts {
        config.max_attempts = n;
    }
    kind.build(robot.clone(), &config)
}

/// The solver names `Robot.ik(solver=...)` accepts, with a one-line description each.
#[pyfunction]
pub fn solver_names() -> Vec<(String, String)> {
    SolverKind::ALL
        .iter()
        .map(|k| (k.name().to_string(), k.description().to_string()))
        .collect()
}

/// The last solver a `Robot` built, kept for the next call with the same name and options.
#[derive(Default)]
pub struct SolverCache {
    entry: Option<(String, SolverOptions, DynSolver)>,
}

impl SolverCache {
    fn get(
        &mut self,
        name: &str,
        options: &SolverOptions,
        robot: &RsRobot,
    ) -> PyResult<&mut DynSolver> {
        let hit = matches!(&self.entry, Some((n, o, _)) if n == name && o == options);
        if !hit {
            let solver = make_solver(name, robot, options)
                .map_err(|e| error(format!("solver '{name}': {e}")))?;
            self.entry = Some((name.to_string(), *options, solver));
        }
        match &mut self.entry {
            Some((_, _, s)) => Ok(s),
            None => Err(error("internal: solver cache is empty")),
        }
    }
}

/// The result of `Robot.ik`. For a batch every field is an array over the rows; for a single
/// (4, 4) or (6,) target `q` is (dof,) and the other fields are scalars.
#[pyclass(module = "robocal", name = "IkResult", frozen, get_all)]
pub struct IkResult {
    /// Joint values (rad, m for prismatic joints), (n, dof): the best attempt of each row,
    /// always within the joint limits.
    pub q: Py<PyAny>,
    /// Whether both tolerances are met, re-checked with FK, (n,) bool.
    pub converged: Py<PyAny>,
    /// `|p_target - p(q)|`, m, (n,).
    pub position_error_m: Py<PyAny>,
    /// Angle between reached and target orientation, rad, (n,).
    pub rotation_error_rad: Py<PyAny>,
    /// Iterations summed over all attempts, (n,) int.
    pub iterations: Py<PyAny>,
    /// Random restarts made (0 for single-attempt solvers), (n,) int.
    pub restarts: Py<PyAny>,
    /// Name of the solver used.
    pub solver: String,
}

#[pymethods]
impl IkResult {
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let converged = self.converged.bind(py);
        let n_ok: usize = match converged.extract::<bool>() {
            Ok(b) => usize::from(b),
            Err(_) => converged.call_method0("sum")?.extract()?,
        };
        let n = converged.len().unwrap_or(1);
        Ok(format!(
            "IkResult(solver={:?}, converged {n_ok}/{n})",
            self.solver
        ))
    }
}

/// Per-row scalars of a solve.
#[derive(Debug, Clone, Copy, Default)]
struct Row {
    converged: bool,
    position_error_m: f64,
    rotation_error_rad: f64,
    iterations: u64,
    restarts: u64,
}

/// Solves `targets[i]` from `seed(i)` for every row of `out_rows`, writing the joints into
/// `out_q` (rows of `dof`). Errors carry the row index.
fn solve_rows(
    solver: &mut dyn IkSolver,
    targets: &[Isometry3<f64>],
    seeds: &Seeds,
    first_row: usize,
    out_q: &mut [f64],
    out_rows: &mut [Row],
    dof: usize,
) -> Result<(), (usize, IkError)> {
    for (k, ((target, q), row)) in targets
        .iter()
        .zip(out_q.chunks_exact_mut(dof))
        .zip(out_rows.iter_mut())
        .enumerate()
    {
        let i = first_row + k;
        let s = solver
            .attempt(target, seeds.get(i, dof))
            .map_err(|e| (i, e))?;
        q.copy_from_slice(&s.q);
        *row = Row {
            converged: s.converged,
            position_error_m: s.position_error_m,
            rotation_error_rad: s.rotation_error_rad,
            iterations: s.iterations as u64,
            restarts: s.restarts as u64,
        };
    }
    Ok(())
}

/// Seeds of a batch.
enum Seeds {
    None,
    Shared(Vec<f64>),
    PerRow(Vec<f64>),
}

impl Seeds {
    fn get(&self, i: usize, dof: usize) -> Option<&[f64]> {
        match self {
            Seeds::None => None,
            Seeds::Shared(s) => Some(s),
            Seeds::PerRow(s) => Some(&s[i * dof..(i + 1) * dof]),
        }
    }
}

/// Rows below which a batch is solved on the calling thread.
const PARALLEL_MIN_ROWS: usize = 32;

fn row_error(single: bool, i: usize, e: &IkError) -> PyErr {
    if single {
        error(e)
    } else {
        error(format!("row {i} (targets[{i}], seeds[{i}]): {e}"))
    }
}

/// `Robot.ik`: see its docstring.
pub fn solve<'py>(
    robot: &Robot,
    py: Python<'py>,
    targets: &ArrayIn<'py>,
    seeds: Option<&ArrayIn<'py>>,
    solver: &str,
    options: SolverOptions,
    parallel: bool,
) -> PyResult<IkResult> {
    let dof = robot.inner().n_joints();
    let tview = targets.as_array();
    // Single target: the fast path, no GIL release, the cached solver.
    if matches!(tview.shape(), [4, 4] | [6]) {
        let target = convert::poses(&tview, "targets")?.poses[0];
        return solve_single(robot, py, &target, seeds, solver, &options);
    }
    let poses = convert::poses(&tview, "targets")?.poses;
    let n = poses.len();
    let seeds = batch_seeds(seeds, n, dof)?;
    let mut q = vec![0.0; n * dof];
    let mut rows = vec![Row::default(); n];
    let name = py.detach(|| -> PyResult<String> {
        let batch = Batch {
            robot,
            solver,
            options: &options,
            poses: &poses,
            seeds: &seeds,
        };
        batch.solve(&mut q, &mut rows, parallel)
    })?;
    let q = Array2::from_shape_vec((n, dof), q).map_err(|e| error(format!("internal: {e}")))?;
    Ok(IkResult {
        q: q.into_pyarray(py).into_any().unbind(),
        converged: PyArray1::from_iter(py, rows.iter().map(|r| r.converged))
            .into_any()
            .unbind(),
        position_error_m: PyArray1::from_iter(py, rows.iter().map(|r| r.position_error_m))
            .into_any()
            .unbind(),
        rotation_error_rad: PyArray1::from_iter(py, rows.iter().map(|r| r.rotation_error_rad))
            .into_any()
            .unbind(),
        iterations: PyArray1::from_iter(py, rows.iter().map(|r| r.iterations))
            .into_any()
            .unbind(),
        restarts: PyArray1::from_iter(py, rows.iter().map(|r| r.restarts))
            .into_any()
            .unbind(),
        solver: name,
    })
}

/// One target solved on the calling thread with the `Robot`'s cached solver, from `seeds`
/// ((dof,) or (1, dof)) when given; the result's fields are scalars and `q` is (dof,).
fn solve_single(
    robot: &Robot,
    py: Python<'_>,
    target: &Isometry3<f64>,
    seeds: Option<&ArrayIn<'_>>,
    solver: &str,
    options: &SolverOptions,
) -> PyResult<IkResult> {
    let rs = robot.inner();
    let dof = rs.n_joints();
    let seed: Option<Vec<f64>> = match seeds {
        None => None,
        Some(s) => {
            let sv = s.as_array();
            match sv.shape() {
                [d] if *d == dof => Some(sv.iter().copied().collect()),
                [1, d] if *d == dof => Some(sv.iter().copied().collect()),
                shape => {
                    return Err(error(format!(
                        "seeds: expected shape ({dof},) for one target and this {dof}-joint robot, got {}",
                        shape_str(shape)
                    )));
                }
            }
        }
    };
    let mut cache = robot
        .cache
        .lock()
        .map_err(|_| error("internal: solver cache poisoned"))?;
    let s = cache.get(solver, options, rs)?;
    let sol = s
        .attempt(target, seed.as_deref())
        .map_err(|e| row_error(true, 0, &e))?;
    let name = s.name();
    drop(cache);
    Ok(IkResult {
        q: PyArray1::from_vec(py, sol.q).into_any().unbind(),
        converged: sol
            .converged
            .into_pyobject(py)?
            .to_owned()
            .into_any()
            .unbind(),
        position_error_m: sol.position_error_m.into_pyobject(py)?.into_any().unbind(),
        rotation_error_rad: sol
            .rotation_error_rad
            .into_pyobject(py)?
            .into_any()
            .unbind(),
        iterations: sol.iterations.into_pyobject(py)?.into_any().unbind(),
        restarts: sol.restarts.into_pyobject(py)?.into_any().unbind(),
        solver: name,
    })
}

/// The seeds of a batch of `n` targets: none, one (dof,) seed shared by every row, or one
/// per row (n, dof).
fn batch_seeds(seeds: Option<&ArrayIn<'_>>, n: usize, dof: usize) -> PyResult<Seeds> {
    Ok(match seeds {
        None => Seeds::None,
        Some(s) => {
            let sv = s.as_array();
            match sv.shape() {
                [d] if *d == dof => Seeds::Shared(sv.iter().copied().collect()),
                [m, d] if *m == n && *d == dof => Seeds::PerRow(sv.iter().copied().collect()),
                shape => {
                    return Err(error(format!(
                        "seeds: expected shape ({n}, {dof}) (one seed per target) or ({dof},), got {}",
                        shape_str(shape)
                    )));
                }
            }
        }
    })
}

/// A batch of targets to solve with one solver name and options.
struct Batch<'a> {
    robot: &'a Robot,
    solver: &'a str,
    options: &'a SolverOptions,
    poses: &'a [Isometry3<f64>],
    seeds: &'a Seeds,
}

impl Batch<'_> {
    /// Solves every row into `q` (rows of dof) and `rows`, and returns the solver's name: on
    /// the calling thread with the cached solver when `parallel` is off, rayon has one
    /// thread or the batch is small, else in chunks on rayon's pool with one solver per chunk.
    /// Errors name the first failed row.
    fn solve(&self, q: &mut [f64], rows: &mut [Row], parallel: bool) -> PyResult<String> {
        let (robot, solver, options) = (self.robot, self.solver, self.options);
        let rs = robot.inner();
        let dof = rs.n_joints();
        let n = self.poses.len();
        let threads = rayon::current_num_threads();
        if !parallel || threads < 2 || n < PARALLEL_MIN_ROWS {
            let mut cache = robot
                .cache
                .lock()
                .map_err(|_| error("internal: solver cache poisoned"))?;
            let s = cache.get(solver, options, rs)?;
            solve_rows(s.as_mut(), self.poses, self.seeds, 0, q, rows, dof)
                .map_err(|(i, e)| row_error(false, i, &e))?;
            return Ok(s.name());
        }
        // Chunks small enough to balance restarts of very different cost, large enough that
        // building a solver per chunk does not count.
        let chunk = n.div_ceil(threads * 8).max(8);
        let first = make_solver(solver, rs, options)
            .map_err(|e| error(format!("solver '{solver}': {e}")))?;
        let name = first.name();
        let results: Vec<Result<(), (usize, IkError)>> = q
            .par_chunks_mut(chunk * dof)
            .zip(rows.par_chunks_mut(chunk))
            .enumerate()
            .map(|(c, (qc, rc))| {
                let start = c * chunk;
                let mut s = make_solver(solver, rs, options).map_err(|e| (start, e))?;
                solve_rows(
                    s.as_mut(),
                    &self.poses[start..start + rc.len()],
                    self.seeds,
                    start,
                    qc,
                    rc,
                    dof,
                )
            })
            .collect();
        if let Some(Err((i, e))) = results.into_iter().find(Result::is_err) {
            return Err(row_error(false, i, &e));
        }
        Ok(name)
    }
}

/// Benchmark aid: solves every row in Rust on one thread, timing each solve alone with
/// `std::time::Instant` (problem conversion outside the timed region), and returns the
/// times in nanoseconds, (n,). `bench/bench_ik.py` compares the binding against it.
#[pyfunction]
#[pyo3(name = "_time_ik_in_rust", signature = (robot, targets, seeds, solver="global", tol=1e-6))]
pub fn time_ik_in_rust<'py>(
    py: Python<'py>,
    robot: &Robot,
    targets: ArrayIn<'py>,
    seeds: ArrayIn<'py>,
    solver: &str,
    tol: f64,
) -> PyResult<Bound<'py, PyArray1<u64>>> {
    let rs = robot.inner();
    let dof = rs.n_joints();
    let poses = convert::poses(&targets.as_array(), "targets")?.poses;
    let (seeds, n, _) = convert::joint_rows(&seeds.as_array(), dof, "seeds")?;
    if n != poses.len() {
        return Err(error(format!(
            "seeds: {n} rows for {} targets",
            poses.len()
        )));
    }
    let options = SolverOptions {
        position_tolerance_m: tol,
        rotation_tolerance_rad: tol,
        max_iterations: None,
        max_attempts: None,
    };
    let mut s =
        make_solver(solver, rs, &options).map_err(|e| error(format!("solver '{solver}': {e}")))?;
    let times = py.detach(|| -> PyResult<Vec<u64>> {
        let mut times = Vec::with_capacity(poses.len());
        for (i, (t, seed)) in poses.iter().zip(seeds.chunks_exact(dof)).enumerate() {
            let t0 = std::time::Instant::now();
            let sol = s.attempt(t, Some(seed));
            let dt = t0.elapsed().as_nanos() as u64;
            sol.map_err(|e| row_error(false, i, &e))?;
            times.push(dt);
        }
        Ok(times)
    })?;
    Ok(PyArray1::from_vec(py, times))
}
