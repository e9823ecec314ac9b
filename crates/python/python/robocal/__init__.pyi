"""Type stubs of robocal (the extension module robocal._robocal)."""

import os
from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
FloatArray = npt.NDArray[np.float64]

__version__: str

class RobocalError(ValueError):
    """Bad input to a robocal function; the message names the argument, row or field."""

def builtin_robots() -> List[str]:
    """The names ``Robot.builtin`` accepts."""

def solver_names() -> List[Tuple[str, str]]:
    """(name, description) of every solver ``Robot.ik(solver=...)`` accepts."""

class IkResult:
    """Result of ``Robot.ik``: arrays over the rows of a batch, or (dof,) ``q`` and scalars
    for a single (4, 4) / (6,) target."""

    q: FloatArray
    """Joint values, rad (m for prismatic joints), (n, dof); within the joint limits."""
    converged: Union[npt.NDArray[np.bool_], bool]
    """Both tolerances met (re-checked with FK), (n,)."""
    position_error_m: Union[FloatArray, float]
    """|p_target - p(q)|, m, (n,)."""
    rotation_error_rad: Union[FloatArray, float]
    """Angle between reached and target orientation, rad, (n,)."""
    iterations: Union[npt.NDArray[np.uint64], int]
    """Iterations summed over all attempts, (n,)."""
    restarts: Union[npt.NDArray[np.uint64], int]
    """Random restarts made, (n,)."""
    solver: str
    """Name of the solver used."""

class Registration:
    """A fitted ``base_from_object`` transform and its diagnostics (metres)."""

    transform: FloatArray
    """(4, 4) base_from_object."""
    method: str
    residuals: FloatArray
    """base_i - T object_i, (n, 3)."""
    residual_norms: FloatArray
    rms_m: float
    max_m: float
    leave_one_out_m: FloatArray
    """Residual of each pair under the fit without it, (n,); NaN where undetermined."""
    outliers: List[int]
    warnings: List[str]
    conditioning: Dict[str, Any]
    polar: Dict[str, Any]
    covariance: Optional[FloatArray]
    """(6, 6) covariance of the fitted frame, SI, order x, y, z, rx, ry, rz (base frame);
    None where no bound is computed (see uncertainty_error)."""
    sigma_m: Optional[float]
    """The measurement sigma the covariance uses, m per coordinate."""
    sigma_source: Optional[str]
    """stated, residuals or residuals-over-stated."""
    rotation_95_rad: Optional[float]
    """95 % bound of the rotation error of every pose moved by the fit, rad."""
    target_bounds_m: Optional[FloatArray]
    """With targets: the 95 % position bound of each target, (m,), m."""
    target_extrapolated: Optional[npt.NDArray[np.bool_]]
    """With targets: whether each lies outside the region of the measured points, (m,)."""
    uncertainty_error: Optional[str]
    """Why there is no covariance."""

class TcpResult:
    """A tool calibration (metres, radians): ``robocal.tcp``."""

    tool: FloatArray
    """(4, 4) flange_from_tcp: the TCP in the flange frame."""
    tool_xyzrpy: FloatArray
    """(6,) the same as [x, y, z, roll, pitch, yaw], R = Rz(yaw) Ry(pitch) Rx(roll)."""
    point_base: FloatArray
    """(3,) the fixed point the tip touched, robot base frame."""
    method: str
    residuals: FloatArray
    """(n,) distance of the TCP from the fixed point per pose; NaN for z / x rows."""
    leave_one_out_m: FloatArray
    """(n,) the same with the pose left out of the fit; NaN for z / x rows."""
    outliers: List[int]
    """0-based indices of the poses flagged as likely outliers."""
    lines: List[int]
    """Line of every pose in the poses file (for arrays: the row, from 1)."""
    rms_m: float
    sigma_m: float
    """Per-coordinate touch sigma from the residuals."""
    dof: int
    uncertainty_95_m: float
    """95 % bound of the TCP position error."""
    uncertainty_95_rad: Optional[float]
    """95 % bound of the tool orientation error; None when the orientation was given."""
    point_uncertainty_95_m: float
    orientation_spread_rad: FloatArray
    """(3,) orientation spread about the principal directions, largest first."""
    warnings: List[str]

class Robot:
    """A serial manipulator. Poses are the TCP in the world frame, metres; joints in rad
    (m for prismatic joints)."""

    @staticmethod
    def builtin(name: str) -> "Robot":
        """A built-in robot: indy7, ur5e, puma560, panda."""
    @staticmethod
    def from_urdf(
        path: str, base_link: Optional[str] = None, tip_link: Optional[str] = None
    ) -> "Robot":
        """The chain base_link -> tip_link of a URDF file (default: root to the only leaf)."""
    @staticmethod
    def from_urdf_string(
        text: str, base_link: Optional[str] = None, tip_link: Optional[str] = None
    ) -> "Robot":
        """Like ``from_urdf``, from the document's text."""
    @staticmethod
    def from_file(path: str) -> "Robot":
        """A robocal TOML model file (or a .urdf)."""
    @staticmethod
    def from_dh(
        table: ArrayLike,
        name: str = "dh-robot",
        limits: Optional[ArrayLike] = None,
        kinds: Optional[str] = None,
        joint_names: Optional[List[str]] = None,
        base: Optional[ArrayLike] = None,
        tool: Optional[ArrayLike] = None,
    ) -> "Robot":
        """Standard DH table (n, 4): a, alpha, d, theta (m, rad, m, rad)."""
    @staticmethod
    def from_mdh(
        table: ArrayLike,
        name: str = "mdh-robot",
        limits: Optional[ArrayLike] = None,
        kinds: Optional[str] = None,
        joint_names: Optional[List[str]] = None,
        base: Optional[ArrayLike] = None,
        tool: Optional[ArrayLike] = None,
    ) -> "Robot":
        """Modified (Craig) DH table (n, 4): a_{i-1}, alpha_{i-1}, d_i, theta_i."""
    @property
    def dof(self) -> int: ...
    @property
    def name(self) -> str: ...
    @property
    def joint_names(self) -> List[str]: ...
    @property
    def joint_kinds(self) -> List[str]: ...
    @property
    def limits(self) -> FloatArray:
        """(dof, 2) lower, upper."""
    @property
    def lower(self) -> FloatArray: ...
    @property
    def upper(self) -> FloatArray: ...
    @property
    def base(self) -> FloatArray:
        """(4, 4) world_from_base."""
    @property
    def tool(self) -> FloatArray:
        """(4, 4) flange_from_tcp."""
    @property
    def source(self) -> str: ...
    def fk(self, q: ArrayLike) -> FloatArray:
        """(4, 4) TCP pose for q (dof,); (n, 4, 4) for q (n, dof)."""
    def link_frames(self, q: ArrayLike) -> FloatArray:
        """(k, 4, 4) poses of every link frame, base to TCP."""
    def jacobian(self, q: ArrayLike, frame: str = "world") -> FloatArray:
        """(6, dof) geometric Jacobian, rows [v; omega]; frame "world" or "tool"."""
    def manipulability(self, q: ArrayLike) -> Union[float, FloatArray]:
        """Yoshikawa W: float for (dof,), (n,) for (n, dof)."""
    def manipulability_measures(self, q: ArrayLike) -> Dict[str, Any]:
        """yoshikawa, singular_values, min_singular_value, condition_number, ..."""
    def within_limits(self, q: ArrayLike) -> bool: ...
    def ik(
        self,
        targets: ArrayLike,
        seeds: Optional[ArrayLike] = None,
        *,
        solver: str = "global",
        tol: Optional[float] = None,
        position_tolerance_m: float = 1e-6,
        rotation_tolerance_rad: float = 1e-6,
        max_iterations: Optional[int] = None,
        max_attempts: Optional[int] = None,
        parallel: bool = True,
    ) -> IkResult:
        """IK for targets (4, 4), (6,), (n, 4, 4) or (n, 6) from seeds None, (dof,) or (n, dof)."""

def register(
    base_pts: ArrayLike,
    object_pts: ArrayLike,
    method: str = "rigid",
    *,
    outlier_factor: float = 3.0,
    outlier_floor_m: float = 1e-6,
    ill_conditioned_ratio: float = 0.02,
    degenerate_ratio: float = 1e-6,
    sigma_m: Optional[float] = None,
    targets: Optional[ArrayLike] = None,
) -> Registration:
    """base_from_object from (n, 3) point pairs; method rigid, similarity, affine, three-point.
    The covariance and, with targets ((m, 3), base frame), their 95 % bounds come along."""

def tcp(
    robot: Optional[Robot] = None,
    poses: Union[str, "os.PathLike[str]", None] = None,
    *,
    joints: Optional[ArrayLike] = None,
    flange_poses: Optional[ArrayLike] = None,
    roles: Optional[List[str]] = None,
    method: Optional[str] = None,
    angle_unit: Optional[str] = None,
    orientation: Optional[ArrayLike] = None,
) -> TcpResult:
    """The tool (flange to TCP) from poses touching one fixed point: a poses CSV file (as
    ``robocal tcp --poses``; angles in degrees unless angle_unit="rad"), joints (n, dof) or
    flange_poses (n, 4, 4) / (n, 6) (angles in rad unless angle_unit="deg"), roles point / z
    / x per row, method 4point / 5point / 6point. Raises RobocalError when the poses cannot
    determine the TCP."""

def check(
    robot: Robot,
    path_poses: ArrayLike,
    start_q: ArrayLike,
    *,
    moves: Optional[str] = None,
    rule: Optional[str] = None,
    w0: Optional[float] = None,
    mu0: Optional[float] = None,
    gain: Optional[float] = None,
    epsilon_position_m: Optional[float] = None,
    epsilon_rotation_rad: Optional[float] = None,
    max_iterations: Optional[int] = None,
    step_length_m: Optional[float] = None,
    step_angle_rad: Optional[float] = None,
    max_deviation_position_m: Optional[float] = None,
    max_deviation_rotation_rad: Optional[float] = None,
    max_joint_step_rad: Optional[float] = None,
    include_joints: bool = False,
) -> Dict[str, Any]:
    """Path feasibility report (the report.json document) as a dict."""

def calibrate(
    robot: Robot,
    base_pts: ArrayLike,
    object_pts: ArrayLike,
    path_poses: ArrayLike,
    base_from_virtual: ArrayLike,
    *,
    start_q: Optional[ArrayLike] = None,
    method: str = "rigid",
    moves: Optional[str] = None,
    allow_branch_change: bool = False,
    rule: Optional[str] = None,
    w0: Optional[float] = None,
    mu0: Optional[float] = None,
    step_length_m: Optional[float] = None,
    step_angle_rad: Optional[float] = None,
    max_deviation_position_m: Optional[float] = None,
    max_deviation_rotation_rad: Optional[float] = None,
    max_joint_step_rad: Optional[float] = None,
) -> Tuple[Dict[str, Any], FloatArray]:
    """Register the real work object from (n, 3) point pairs (base frame / object frame, m),
    move the path (work-object frame) onto it and check it with closed-loop IK.

    Returns (report, base_path): the report.json document as a dict with a ``calibration``
    section, and the corrected path, (n, 4, 4) in the robot base frame, metres.
    """

class Program:
    """A parsed robot program (URScript, KUKA KRL, ABB RAPID, Fanuc LS)."""
    @property
    def dialect(self) -> str:
        """The dialect name: urscript, krl, rapid or fanuc."""
    @property
    def files(self) -> List[str]:
        """The source file names, in the program's order."""
    @property
    def motions(self) -> List[Dict[str, Any]]:
        """The motions in program order, as in ``show()["motions"]``."""
    def show(self) -> Dict[str, Any]:
        """dialect, files, motions (file, line, move, target, via, frame, tool), frames,
        tools, not_understood; targets in the motion's frame, metres, quaternion wxyz."""
    def correct(
        self,
        correction: ArrayLike,
        mode: str = "targets",
        robot: Optional[Robot] = None,
        frames: Optional[Dict[str, ArrayLike]] = None,
        scope: str = "work-object",
        work_object: Optional[str] = None,
    ) -> Dict[str, bytes]:
        """Apply the base-frame correction C ((4, 4) or (6,), real = C * virtual, metres) to
        the motions in scope: "work-object" (default; the registered work object's motions,
        named by work_object or the program's one frame, and the joint targets between them;
        homes and other frames stay byte-identical) or "all". mode "targets" moves the
        targets, "frame" only the frame declarations. Returns every file, corrected, as file
        name -> bytes (nothing is written)."""
    def correct_motions(
        self,
        correction: ArrayLike,
        mode: str = "targets",
        robot: Optional[Robot] = None,
        frames: Optional[Dict[str, ArrayLike]] = None,
        scope: str = "work-object",
        work_object: Optional[str] = None,
    ) -> Dict[str, Any]:
        """As correct, with one verdict per motion: files, motions (line, file, name, frame,
        kind, verdict: corrected | corrected_through_frame | left_as_is | not_corrected,
        reason), verdict_counts, fully_corrected, work_object."""
    def calibrate(
        self,
        robot: Robot,
        base_pts: ArrayLike,
        object_pts: ArrayLike,
        base_from_virtual: ArrayLike,
        *,
        start_q: Optional[ArrayLike] = None,
        mode: str = "targets",
        scope: str = "work-object",
        work_object: Optional[str] = None,
        frames: Optional[Dict[str, ArrayLike]] = None,
        tool_given: bool = False,
    ) -> Dict[str, Any]:
        """What `robocal calibrate` runs on a program: register, correct the motions in
        scope, check, write, read back and check again as written. Returns report (with
        program verdicts and written_program), files (name -> bytes) and
        runnable_as_written."""

def load_program(path: Union[str, os.PathLike], dialect: Optional[str] = None) -> Program:
    """Load the robot program at path; the dialect is detected unless given."""
