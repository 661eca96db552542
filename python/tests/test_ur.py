"""lyapac.model: FK, Jacobians and IK against the C++ FK (the CLI's JSON) and each other."""
import math

import numpy as np
import pytest

import lyapac
from conftest import cli_json

CONFIGS = [
    [0.0, -1.5708, 0.0, -1.5708, 0.0, 0.0],
    [0.1, -1.2, 1.3, -1.6, -1.57, 0.3],
    [2.0943951023931953, 0.0, 0.0, 0.0, 0.0, 0.0],
    [-0.7, 0.4, -2.2, 1.1, 0.9, -3.0],
]


def test_model_names_and_limits(ur10):
    assert "ur10" in lyapac.model_names() and "ur5e" in lyapac.model_names()
    assert ur10.name == "ur10" and ur10.frame == "base"
    assert ur10.qd_max.shape == (6,) and np.all(ur10.qd_max > 0)
    assert len(ur10.dh) == 6
    assert ur10.fk_second_derivative_bound() > 0


@pytest.mark.parametrize("model,frame", [("ur10", "base"), ("ur10e", "base_link"), ("ur5e", "base")])
def test_fk_bit_equal_to_cli(cli, model, frame):
    """The CLI prints the C++ FK with nlohmann::json's round-trip digits: equality is exact."""
    m = lyapac.model(model, frame)
    for q in CONFIGS:
        ref = cli_json(cli, "fk", "--model", model, "--frame", frame, "--", *map(repr, q))
        T = m.fk(np.array(q))
        assert T[:3, 3].tolist() == ref["position"]
        assert T[:3, :3].tolist() == ref["rotation"]
        assert T[3].tolist() == [0.0, 0.0, 0.0, 1.0]
        assert m.position(q).tolist() == ref["position"]


def test_jacobian_bit_equal_to_cli(cli, ur10):
    for q in CONFIGS:
        ref = cli_json(cli, "jacobian", "--model", "ur10", "--", *map(repr, q))
        assert ur10.jacobian(q).tolist() == ref["position_jacobian"]
        assert ur10.geometric_jacobian(q).tolist() == ref["geometric_jacobian"]


def test_jacobian_matches_central_differences(ur10):
    q = np.array(CONFIGS[1])
    h = 1e-6  # central differences: error ~ h^2 * |f'''| + eps/h, about 1e-10 here
    fd = np.column_stack([(ur10.position(q + h * e) - ur10.position(q - h * e)) / (2 * h)
                          for e in np.eye(6)])
    assert np.max(np.abs(fd - ur10.jacobian(q))) < 1e-8


def test_fk_accepts_lists_and_integer_arrays(ur10):
    assert np.array_equal(ur10.fk([0, 0, 0, 0, 0, 0]), ur10.fk(np.zeros(6)))
    assert np.array_equal(ur10.fk(np.zeros(6, dtype=int)), ur10.fk(np.zeros(6)))


def test_ik_branches_reproduce_the_pose(ur10):
    q = np.array(CONFIGS[1])
    T = ur10.fk(q)
    branches = ur10.ik(T)
    assert len(branches) == 8
    valid = [b for b in branches if b["valid"]]
    assert len(valid) >= 1
    for b in valid:
        assert np.max(np.abs(ur10.fk(b["q"]) - T)) < 1e-9
    assert ur10.branch_of(q) in [b["branch"] for b in valid]


def test_ik_nearest_finds_the_seed(ur10):
    q = np.array(CONFIGS[3])
    n = ur10.ik_nearest(ur10.fk(q), seed=q)
    assert n is not None
    assert n["distance_rad"] < 1e-8
    assert np.max(np.abs(n["q"] - q)) < 1e-8


def test_ik_with_seed_moves_branches_near_it(ur10):
    q = np.array(CONFIGS[1])
    seed = q + 2 * math.pi * np.array([0, 0, 0, 1, 0, 0])  # q4 + 2pi is within UR's +-2pi
    branches = {b["branch"]: b for b in ur10.ik(ur10.fk(q), seed=seed)}
    own = branches[ur10.branch_of(q)]
    assert own["valid"] and np.max(np.abs(own["q"] - seed)) < 1e-8


def test_fk_wrong_shape_names_q(ur10):
    with pytest.raises(ValueError, match=r"q: expected shape \(6,\), got \(5,\)"):
        ur10.fk(np.zeros(5))
    with pytest.raises(ValueError, match=r"q: expected shape"):
        ur10.jacobian(np.zeros((2, 6)))


def test_fk_nan_names_the_entry(ur10):
    q = np.zeros(6)
    q[2] = float("nan")
    with pytest.raises(ValueError, match=r"q\[2\]: expected a finite value, got nan"):
        ur10.fk(q)


def test_fk_non_numeric_is_value_error(ur10):
    with pytest.raises(ValueError, match="q: expected an array of numbers"):
        ur10.fk("not a vector")


def test_unknown_model_is_value_error():
    with pytest.raises(ValueError, match="ur11"):
        lyapac.model("ur11")


def test_ik_rejects_a_non_rotation(ur10):
    T = np.eye(4)
    T[0, 0] = 2.0
    with pytest.raises(ValueError):
        ur10.ik(T)
