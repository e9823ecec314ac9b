"""Registration and the path check: round trips with known answers."""

import numpy as np
import pytest

import robocal


def rigid(rng):
    a = rng.normal(size=(3, 3))
    qm, r = np.linalg.qr(a)
    qm = qm @ np.diag(np.sign(np.diag(r)))
    if np.linalg.det(qm) < 0:
        qm[:, 0] *= -1
    t = np.eye(4)
    t[:3, :3] = qm
    t[:3, 3] = rng.uniform(-0.5, 0.5, 3)
    return t


def apply(t, pts):
    return pts @ t[:3, :3].T + t[:3, 3]


@pytest.mark.parametrize("method", ["rigid", "similarity", "affine"])
def test_register_recovers_transform(method):
    rng = np.random.default_rng(30)
    truth = rigid(rng)
    obj = rng.uniform(-0.2, 0.2, size=(8, 3))
    base = apply(truth, obj)
    fit = robocal.register(base, obj, method=method)
    assert fit.method == method
    np.testing.assert_allclose(fit.transform, truth, atol=1e-9)
    assert fit.rms_m < 1e-9 and fit.max_m < 1e-9
    assert fit.residuals.shape == (8, 3) and fit.residual_norms.shape == (8,)
    assert fit.leave_one_out_m.shape == (8,)
    assert fit.outliers == []
    assert fit.polar["orthonormality_error"] < 1e-9
    assert fit.conditioning["source_spread_m"].shape == (3,)
    assert method in repr(fit)


def test_register_three_point_and_lists():
    obj = [[0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.1, 0.2, 0.0]]
    truth = np.eye(4)
    truth[:3, 3] = [0.5, -0.1, 0.2]
    base = apply(truth, np.array(obj))
    fit = robocal.register(base.tolist(), obj, method="three-point")
    np.testing.assert_allclose(fit.transform, truth, atol=1e-12)


def test_register_flags_outlier():
    rng = np.random.default_rng(31)
    truth = rigid(rng)
    obj = rng.uniform(-0.3, 0.3, size=(10, 3))
    base = apply(truth, obj) + rng.normal(0, 1e-5, size=(10, 3))
    base[6] += [0.005, 0.0, 0.0]
    fit = robocal.register(base, obj)
    assert fit.outliers == [6]
    assert np.argmax(fit.leave_one_out_m) == 6
    assert any("pair #7" in w for w in fit.warnings)
    # residuals are base - T object
    np.testing.assert_allclose(fit.residuals, base - apply(fit.transform, obj), atol=1e-12)
    np.testing.assert_allclose(fit.residual_norms, np.linalg.norm(fit.residuals, axis=1))
    assert fit.rms_m == pytest.approx(np.sqrt(np.mean(fit.residual_norms**2)))


def test_register_returns_covariance_and_bounds():
    rng = np.random.default_rng(32)
    truth = rigid(rng)
    obj = rng.uniform(-0.2, 0.2, size=(8, 3))
    sigma = 1e-4
    base = apply(truth, obj) + rng.normal(0, sigma, size=(8, 3))
    inside = apply(truth, np.array([[0.0, 0.0, 0.0]]))
    far = apply(truth, np.array([[1.5, 0.0, 0.0]]))
    fit = robocal.register(base, obj, sigma_m=sigma, targets=np.vstack([inside, far]))
    assert fit.covariance.shape == (6, 6)
    np.testing.assert_allclose(fit.covariance, fit.covariance.T, atol=1e-20)
    assert np.all(np.linalg.eigvalsh(fit.covariance) > 0)
    assert fit.sigma_m == sigma and fit.sigma_source == "stated"
    assert fit.target_bounds_m.shape == (2,)
    # a target at the centre of the points: a fraction of a mm; 1.5 m away: larger, extrapolated
    assert 0 < fit.target_bounds_m[0] < 3 * sigma
    assert fit.target_bounds_m[1] > 3 * fit.target_bounds_m[0]
    assert list(fit.target_extrapolated) == [False, True]
    assert 0 < fit.rotation_95_rad < 0.01
    # without a stated sigma, from the residuals
    est = robocal.register(base, obj)
    assert est.sigma_source == "residuals" and est.target_bounds_m is None
    # the three-point method has none, and says why
    three = robocal.register(base[:3], obj[:3], method="three-point")
    assert three.covariance is None and "three-point" in three.uncertainty_error


def test_check_feasible_line(indy7):
    q0 = np.array([0.2, -0.4, -1.0, 0.3, -1.2, 0.1])
    start = indy7.fk(q0)
    end = start.copy()
    end[0, 3] += 0.1
    report = robocal.check(indy7, np.stack([start, end]), q0, include_joints=True)
    assert report["feasible"] is True
    assert report["samples"] == 101
    assert report["max_position_deviation_m"] < 1e-5
    assert report["robot"] == "indy7"
    assert report["path_length_m"] == pytest.approx(0.1, abs=1e-9)
    assert len(report["segments"]) == 1 and len(report["waypoints"]) == 2
    joints = report["joints"]
    assert joints.shape == (101, 6)
    np.testing.assert_allclose(indy7.fk(joints[-1])[:3, 3], end[:3, 3], atol=1e-5)
    assert report["waypoint_samples"] == [0, 100]
    # The report robocal check writes: the given start is stated and kept (no branch change).
    np.testing.assert_allclose(report["start_joints_given"], q0)
    assert report["branch_changed"] is False


def test_check_rule_and_w0_are_one_parameter_set(indy7):
    q0 = np.array([0.2, -0.4, -1.0, 0.3, -1.2, 0.1])
    start = indy7.fk(q0)
    end = start.copy()
    end[0, 3] += 0.05
    poses = np.stack([start, end])
    default = robocal.check(indy7, poses, q0)
    assert default["rule"] == "wdls" and default["params"]["rule"] == "wdls"
    plain = robocal.check(indy7, poses, q0, rule="dls-manip", w0=0.02)
    assert plain["rule"] == "dls-manip" and plain["params"]["rule"] == "dls-manip"
    assert plain["params"]["w0"] == pytest.approx(0.02)
    with pytest.raises(robocal.RobocalError, match="unknown step rule 'nope'"):
        robocal.check(indy7, poses, q0, rule="nope")


def test_check_unreachable_is_reported_not_raised(indy7):
    q0 = np.zeros(6)
    start = indy7.fk(q0)
    far = start.copy()
    far[0, 3] += 3.0
    report = robocal.check(indy7, np.stack([start, far]), q0, moves="LL", step_length_m=0.01)
    assert report["feasible"] is False
    assert report["max_position_deviation_m"] > 1.0
    assert report["params"]["step_length_m"] == pytest.approx(0.01)


def test_check_joint_move(indy7):
    q0 = np.array([0.2, -0.4, -1.0, 0.3, -1.2, 0.1])
    q1 = q0 + 0.3
    report = robocal.check(indy7, np.stack([indy7.fk(q0), indy7.fk(q1)]), q0, moves="LJ")
    assert report["feasible"] is True
    assert report["segments"][0]["move"] == "J"
