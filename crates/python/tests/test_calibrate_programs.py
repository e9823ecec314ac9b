"""calibrate (the facade's whole calibration) and the robot-program functions, cross-checked
against numpy computations that share nothing with the library."""

from pathlib import Path

import numpy as np
import pytest

import robocal

PROGRAMS = Path(__file__).resolve().parents[3] / "fixtures" / "programs"
GLUE = PROGRAMS / "glue_bead.script"


def rotvec(r):
    """Rodrigues: the rotation matrix of a rotation vector (URScript's rx, ry, rz)."""
    r = np.asarray(r, dtype=float)
    a = np.linalg.norm(r)
    if a < 1e-15:
        return np.eye(3)
    k = r / a
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(a) * kx + (1 - np.cos(a)) * kx @ kx


def ur_pose(p):
    t = np.eye(4)
    t[:3, :3] = rotvec(p[3:])
    t[:3, 3] = p[:3]
    return t


def quat_matrix(q):
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def target_matrix(t):
    m = np.eye(4)
    m[:3, :3] = quat_matrix(t["quaternion_wxyz"])
    m[:3, 3] = t["position_m"]
    return m


def small_correction():
    c = np.eye(4)
    c[:3, :3] = rotvec([0.004, -0.003, 0.01])
    c[:3, 3] = [0.003, -0.002, 0.0015]
    return c


def motion_at(motions, line):
    (m,) = [m for m in motions if m["line"] == line]
    return m


def line_of(text, needle):
    (i,) = [i for i, l in enumerate(text.splitlines()) if needle in l]
    return i + 1


# --- calibrate ------------------------------------------------------------------------------


def calibration_case(indy7):
    q0 = np.array([0.2, -0.4, -1.0, 0.3, -1.2, 0.1])
    base_from_virtual = indy7.fk(q0)
    shift = np.eye(4)
    shift[:3, :3] = rotvec([0.0, 0.0, 0.01])
    shift[:3, 3] = [0.002, -0.001, 0.0005]
    base_from_real = shift @ base_from_virtual
    obj = np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1], [0.05, 0.05, 0.02]])
    base = obj @ base_from_real[:3, :3].T + base_from_real[:3, 3]
    path = np.stack([np.eye(4), np.eye(4), np.eye(4)])
    path[1, 0, 3] = 0.05
    path[2, :2, 3] = [0.05, 0.03]
    return q0, base_from_virtual, base_from_real, base, obj, path


def test_calibrate_moves_path_onto_real_object(indy7):
    q0, bfv, bfr, base, obj, path = calibration_case(indy7)
    report, base_path = robocal.calibrate(indy7, base, obj, path, bfv, start_q=q0)
    assert report["feasible"] is True
    assert report["robot"] == "indy7"
    assert base_path.shape == (3, 4, 4)
    # Independent: the CAD path placed on the real object is base_from_real @ pose.
    for k in range(3):
        np.testing.assert_allclose(base_path[k], bfr @ path[k], atol=1e-9)
    cal = report["calibration"]
    assert cal["method"] == "rigid" and cal["pairs"] == 5
    assert cal["residual_rms_m"] < 1e-9
    np.testing.assert_allclose(cal["base_from_real"], bfr, atol=1e-9)
    np.testing.assert_allclose(cal["base_correction"], bfr @ np.linalg.inv(bfv), atol=1e-9)
    want = [np.linalg.norm((bfr @ p)[:3, 3] - (bfv @ p)[:3, 3]) for p in path]
    np.testing.assert_allclose(cal["waypoint_correction_m"], want, atol=1e-9)
    assert report["max_position_deviation_m"] < 1e-5


def test_calibrate_takes_the_rule_and_w0_as_one_parameter_set(indy7):
    q0, bfv, bfr, base, obj, path = calibration_case(indy7)
    report, _ = robocal.calibrate(indy7, base, obj, path, bfv, start_q=q0, rule="dls-manip", w0=0.02)
    assert report["rule"] == "dls-manip" and report["params"]["rule"] == "dls-manip"
    assert report["params"]["w0"] == pytest.approx(0.02)
    with pytest.raises(robocal.RobocalError, match="unknown step rule 'nope'"):
        robocal.calibrate(indy7, base, obj, path, bfv, rule="nope")
    with pytest.raises(robocal.RobocalError, match="w0"):
        robocal.calibrate(indy7, base, obj, path, bfv, start_q=q0, w0=-1.0)


def test_calibrate_without_start_searches_branches(indy7):
    q0, bfv, bfr, base, obj, path = calibration_case(indy7)
    report, base_path = robocal.calibrate(indy7, base, obj, path, bfv, moves="LLJ")
    assert report["feasible"] is True
    np.testing.assert_allclose(base_path[2], bfr @ path[2], atol=1e-9)
    assert report["segments"][1]["move"] == "J"


def test_calibrate_bad_input(indy7):
    q0, bfv, bfr, base, obj, path = calibration_case(indy7)
    with pytest.raises(robocal.RobocalError, match="base_pts has 4 points, object_pts has 5"):
        robocal.calibrate(indy7, base[:4], obj, path, bfv)
    with pytest.raises(robocal.RobocalError, match="method"):
        robocal.calibrate(indy7, base, obj, path, bfv, method="nonsense")
    with pytest.raises(robocal.RobocalError, match="base_from_virtual"):
        robocal.calibrate(indy7, base, obj, path, np.stack([bfv, bfv]))
    with pytest.raises(robocal.RobocalError, match="start_q"):
        robocal.calibrate(indy7, base, obj, path, bfv, start_q=np.zeros(5))
    with pytest.raises(robocal.RobocalError, match="regist"):
        robocal.calibrate(indy7, base[:2], obj[:2], path, bfv)


# --- programs -------------------------------------------------------------------------------


def test_load_program_show():
    prog = robocal.load_program(GLUE)
    assert prog.dialect == "urscript"
    # `files` are the paths as given; the corrected files are named by their base names.
    assert [Path(f).name for f in prog.files] == ["glue_bead.script"]
    doc = prog.show()
    assert set(doc) >= {"dialect", "files", "motions", "frames", "tools", "not_understood"}
    assert doc["motions"] == prog.motions
    text = GLUE.read_text()
    line = line_of(text, "movel(p[0.300000, -0.200000")
    m = motion_at(prog.motions, line)
    assert m["move"] == "linear"
    assert m["frame"] is None
    want = ur_pose([0.3, -0.2, 0.25, 2.221441, -2.221441, 0.0])
    np.testing.assert_allclose(target_matrix(m["target"]), want, atol=1e-9)
    home = motion_at(prog.motions, line_of(text, "movej(home_q, a=1.396"))
    np.testing.assert_allclose(home["target"]["joints_rad"], [0, -1.5708, 1.5708, -1.5708, -1.5708, 0])
    assert "glue_bead.script" in repr(prog)


def test_load_program_str_path_and_dialect():
    prog = robocal.load_program(str(GLUE), dialect="urscript")
    assert prog.dialect == "urscript"
    with pytest.raises(robocal.RobocalError, match="unknown dialect 'no-such-dialect'"):
        robocal.load_program(GLUE, dialect="no-such-dialect")
    assert robocal.load_program(GLUE, dialect="UR").dialect == "urscript"
    with pytest.raises(robocal.RobocalError, match="missing.script"):
        robocal.load_program(PROGRAMS / "missing.script")


def test_correct_targets_matches_numpy(tmp_path):
    ur5e = robocal.Robot.builtin("ur5e")
    prog = robocal.load_program(GLUE)
    c = small_correction()
    files = prog.correct(c, robot=ur5e, scope="all")
    assert list(files) == ["glue_bead.script"]
    new = files["glue_bead.script"]
    assert isinstance(new, bytes)
    out = tmp_path / "glue_bead.script"
    out.write_bytes(new)
    again = robocal.load_program(out)
    text = GLUE.read_text()
    # A base-frame target: C * T.
    line = line_of(text, "movel(p[0.300000, -0.200000")
    t = ur_pose([0.3, -0.2, 0.25, 2.221441, -2.221441, 0.0])
    got = target_matrix(motion_at(again.motions, line)["target"])
    np.testing.assert_allclose(got[:3, 3], (c @ t)[:3, 3], atol=2e-6)
    np.testing.assert_allclose(got[:3, :3], (c @ t)[:3, :3], atol=2e-5)
    # A target in frame F = Plane_1: F^-1 C F t, still written relative to Plane_1.
    f = ur_pose([0.41235, -0.10562, 0.02250, 0.0, 0.0, 1.5708])
    line = line_of(text, "p[0.25, 0.05, 0.002")
    t = ur_pose([0.25, 0.05, 0.002, 3.141593, 0.0, 0.0])
    want = np.linalg.inv(f) @ c @ f @ t
    m = motion_at(again.motions, line)
    assert m["frame"] == motion_at(prog.motions, line)["frame"]
    got = target_matrix(m["target"])
    np.testing.assert_allclose(got[:3, 3], want[:3, 3], atol=2e-5)
    np.testing.assert_allclose(got[:3, :3], want[:3, :3], atol=2e-5)
    # A joint target is re-solved: its TCP moves by C.
    line = line_of(text, "movej([0.1, -1.4")
    q_old = np.array(motion_at(prog.motions, line)["target"]["joints_rad"])
    q_new = np.array(motion_at(again.motions, line)["target"]["joints_rad"])
    np.testing.assert_allclose(ur5e.fk(q_new), c @ ur5e.fk(q_old), atol=1e-4)
    # Lines without targets are byte-identical.
    old_lines, new_lines = GLUE.read_bytes().splitlines(), new.splitlines()
    assert len(old_lines) == len(new_lines)
    for a, b in zip(old_lines, new_lines):
        if b"move" not in a and b"p[" not in a and b"[" not in a:
            assert a == b


def test_correct_identity_is_lossless():
    prog = robocal.load_program(GLUE)
    files = prog.correct(np.eye(4), robot=robocal.Robot.builtin("ur5e"))
    assert files["glue_bead.script"] == GLUE.read_bytes()


def test_correct_errors():
    prog = robocal.load_program(GLUE)
    c = small_correction()
    with pytest.raises(robocal.RobocalError, match="mode"):
        prog.correct(c, mode="sideways")
    with pytest.raises(robocal.RobocalError, match="correction"):
        prog.correct(np.eye(3))
    with pytest.raises(robocal.RobocalError, match="scope"):
        prog.correct(c, scope="everything")
    # Every motion moved: joint targets need a robot to be re-solved.
    with pytest.raises(robocal.RobocalError):
        prog.correct(c, scope="all")
    # Frame mode refuses to move base-frame Cartesian targets.
    with pytest.raises(robocal.RobocalError):
        prog.correct(c, mode="frame", scope="all")
    with pytest.raises(robocal.RobocalError, match="frames"):
        prog.correct(c, robot=robocal.Robot.builtin("ur5e"), frames={"X": np.eye(3)})


def test_correct_frame_mode_moves_the_declared_frame_only(tmp_path):
    src = PROGRAMS / "weld_seam.src"
    prog = robocal.load_program(src)
    c = small_correction()
    files = prog.correct(c, mode="frame")
    new = files["weld_seam.src"]
    old_lines, new_lines = src.read_bytes().splitlines(), new.splitlines()
    changed = [i for i, (a, b) in enumerate(zip(old_lines, new_lines)) if a != b]
    assert len(old_lines) == len(new_lines) and len(changed) == 1
    out = tmp_path / "weld_seam.src"
    out.write_bytes(new)
    again = robocal.load_program(out)
    (f_old,) = prog.show()["frames"]
    (f_new,) = again.show()["frames"]
    assert f_new["name"] == f_old["name"]
    want = c @ target_matrix(f_old)
    got = target_matrix(f_new)
    np.testing.assert_allclose(got[:3, 3], want[:3, 3], atol=2e-6)
    np.testing.assert_allclose(got[:3, :3], want[:3, :3], atol=2e-5)
    # The targets relative to the frame are untouched.
    assert _by_name(again.motions) == _by_name(prog.motions)


def test_correct_undeclared_frame_needs_frames():
    prog = robocal.load_program(PROGRAMS / "pick_place.src")
    c = small_correction()
    with pytest.raises(robocal.RobocalError, match=r"BASE_DATA\[2\]"):
        prog.correct(c, robot=robocal.Robot.builtin("indy7"), scope="all")
    f = np.eye(4)
    f[:3, 3] = [0.8, 0.1, 0.3]
    files = prog.correct(
        c, robot=robocal.Robot.builtin("indy7"), frames={"BASE_DATA[2]": f}, scope="all"
    )
    assert set(files) == {Path(f).name for f in prog.files}


def _by_name(motions):
    """Motions with each `file` reduced to its base name (the same program read from elsewhere)."""
    return [{**m, "file": Path(m["file"]).name} for m in motions]


def test_correct_moves_only_the_work_object_by_default():
    prog = robocal.load_program(GLUE)
    c = small_correction()
    out = prog.correct_motions(c, robot=robocal.Robot.builtin("ur5e"))
    assert out["work_object"] == "Plane_1"
    text = GLUE.read_text()
    verdicts = {m["line"]: m["verdict"] for m in out["motions"]}
    assert verdicts[line_of(text, "p[0.25, 0.05, 0.002")] == "corrected"
    # The home, the base-frame targets and the joint target after the bead stay as they are.
    for needle in ["movej(home_q, a=1.396", "movel(p[0.300000, -0.200000", "movej([0.1, -1.4"]:
        assert verdicts[line_of(text, needle)] == "left_as_is", needle
    new = out["files"]["glue_bead.script"].splitlines()
    old = GLUE.read_bytes().splitlines()
    for needle in ["movel(p[0.300000, -0.200000", "movej([0.1, -1.4"]:
        i = line_of(text, needle) - 1
        assert new[i] == old[i]
    counts = out["verdict_counts"]
    assert counts["corrected"] > 0 and counts["left_as_is"] >= 3
    assert out["fully_corrected"] is True
    # correct() gives the same files.
    assert prog.correct(c, robot=robocal.Robot.builtin("ur5e")) == out["files"]


def test_program_calibrate_is_the_facades_program_calibration(tmp_path):
    ur5e = robocal.Robot.builtin("ur5e")
    prog = robocal.load_program(GLUE)
    # The CAD work object is the program's frame Plane_1; the real one is 3, -2, 1 mm away.
    plane = ur_pose([0.41235, -0.10562, 0.02250, 0.0, 0.0, 1.5708])
    offset = np.array([0.003, -0.002, 0.001])
    obj = np.array([[0, 0, 0], [0.2, 0, 0], [0, 0.15, 0], [0.2, 0.15, 0.06]], dtype=float)
    base = (plane[:3, :3] @ obj.T).T + plane[:3, 3] + offset
    out = prog.calibrate(ur5e, base, obj, plane)
    report = out["report"]
    assert report["written_program"]["checked_again"] is True
    assert report["program"]["work_object"] == "Plane_1"
    new = out["files"]["glue_bead.script"]
    (tmp_path / "glue_bead.script").write_bytes(new)
    again = robocal.load_program(tmp_path / "glue_bead.script")
    text = GLUE.read_text()
    line = line_of(text, "p[0.25, 0.05, 0.002")
    t = ur_pose([0.25, 0.05, 0.002, 3.141593, 0.0, 0.0])
    want = plane @ t
    want[:3, 3] += offset
    got = plane @ target_matrix(motion_at(again.motions, line)["target"])
    np.testing.assert_allclose(got[:3, 3], want[:3, 3], atol=2e-6)
    # The home stays byte for byte.
    i = line_of(text, "movej(home_q, a=1.396") - 1
    assert new.splitlines()[i] == GLUE.read_bytes().splitlines()[i]
    written = report["written_program"]["verdict"]
    assert out["runnable_as_written"] == (written in ("feasible", "regenerated"))
    # A CAD work object that differs from the program's declaration is refused, naming both.
    moved = plane.copy()
    moved[0, 3] += 0.01
    with pytest.raises(robocal.RobocalError, match="Plane_1"):
        prog.calibrate(ur5e, base, obj, moved)
