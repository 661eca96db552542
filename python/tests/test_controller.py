"""lyapac.simulate, controllers and the Lyapunov filter as callables, the reference curve."""
import json
import os

import numpy as np
import pytest

import lyapac
from conftest import PAPER_SIM, run_cli


def test_simulate_arrays_and_summary(paper_sim):
    run = lyapac.simulate(paper_sim, controller="clik", duration_s=1.0)
    n = 500
    assert run["t"].shape == (n,) and run["q"].shape == (n, 6) and run["e"].shape == (n, 3)
    assert run["clamped"].dtype == bool
    s = run["summary"]
    assert s["controller"] == "clik" and s["steps"] == n
    assert s["final_error_m"] == run["e_norm"][-1] or s["final_error_m"] > 0
    assert lyapac.step_status_names()[0] == "ok"


def test_simulate_summary_bit_equal_to_cli(cli, paper_sim, tmp_path):
    out = str(tmp_path / "sim")
    run_cli(cli, "simulate", PAPER_SIM, "--out", out, "--controller", "ac", "--duration-s", "0.5")
    with open(os.path.join(out, "summary.json")) as f:
        ref = json.load(f)
    s = lyapac.simulate(paper_sim, controller="ac", duration_s=0.5)["summary"]
    for key in ("accumulated_cost", "rms_error_m", "final_error_m", "max_abs_joint_speed_rad_s",
                "steps", "clamped_steps"):
        assert s[key] == ref[key], key


def test_simulate_writes_the_run_directory(paper_sim, tmp_path):
    out = tmp_path / "run"
    lyapac.simulate(paper_sim, controller="dls", duration_s=0.1, out=str(out))
    assert (out / "steps.csv").exists() and (out / "summary.json").exists()


def test_simulate_unknown_controller_names_it(paper_sim):
    with pytest.raises(ValueError, match="controller: expected one of .*got 'klik'"):
        lyapac.simulate(paper_sim, controller="klik")


def test_simulate_bad_duration(paper_sim):
    with pytest.raises(ValueError, match="duration_s"):
        lyapac.simulate(paper_sim, duration_s=0.0)


def test_controller_callable_reproduces_simulate(paper_sim):
    """Stepping a controller on q(k+1) = q(k) + T u(k) (eq. 1) is the simulation's loop."""
    ctl = lyapac.make_controller(paper_sim, "clik")
    ref = lyapac.make_reference(paper_sim)
    T = paper_sim.sample_time_s
    run = lyapac.simulate(paper_sim, controller="clik", duration_s=0.1)
    q = paper_sim.q0
    for k in range(50):
        out = ctl(k, q, ref(k * T), ref((k + 1) * T))
        assert out.status == "ok"
        assert np.allclose(out.u, run["u"][k], rtol=0, atol=1e-12)
        q = q + T * out.u
    assert ctl.name == "clik" and not ctl.learns and ctl.lyapunov_filter is None


def test_make_controller_unknown_name(paper_sim):
    with pytest.raises(ValueError, match="controller: expected one of"):
        lyapac.make_controller(paper_sim, "nope")


def test_reference_curve(paper_sim):
    ref = lyapac.make_reference(paper_sim)
    assert np.allclose(ref(0.0), [0.0, -0.3, 0.75], atol=1e-15)
    assert ref.positions(np.linspace(0, 1, 11)).shape == (11, 3)


def test_lyapunov_filter_decreases_v(paper_sim, ur10):
    ctl = lyapac.make_controller(paper_sim, "ac-certified")
    f = ctl.lyapunov_filter
    assert f is not None and f.constants["alpha"] > 0
    q = paper_sim.q0 + 0.3
    e = np.array([0.05, -0.02, 0.01])
    G = np.array([0.0, 1e-4, 0.0])
    J = ur10.jacobian(q)
    r = f(np.zeros(6), e, G, J)
    assert r["u"].shape == (6,)
    assert r["g"] <= 0.0
    assert f.constraint(r["u"], e, G, J) <= 0.0
    assert np.all(np.abs(r["u"]) <= ur10.qd_max)


def test_standalone_filter_and_bad_input(paper_sim, ur10):
    f = lyapac.LyapunovFilter(ur10, 0.002, np.eye(3) * 10, np.eye(6) * 0.1, alpha=1e-3)
    q = np.full(6, 0.3)
    r = f(np.ones(6) * 0.1, np.array([0.02, 0.0, 0.0]), np.zeros(3), ur10.jacobian(q))
    assert r["flags"] >= 0
    names = lyapac.filter_flag_names()
    assert names == {"active": 1, "box_active": 2, "constraint": 4, "infeasible": 8, "in_ball": 16}
    assert r["flags"] & ~sum(names.values()) == 0
    # A zero command at rest leaves V(e) unchanged (G = 0): the filter must change it.
    z = f(np.zeros(6), np.array([0.02, 0.0, 0.0]), np.zeros(3), ur10.jacobian(q))
    assert z["flags"] & names["active"] and z["flags"] & names["constraint"]
    assert not z["flags"] & names["infeasible"]
    with pytest.raises(ValueError, match=r"e\[1\]: expected a finite value"):
        f(np.zeros(6), np.array([0.0, float("nan"), 0.0]), np.zeros(3), ur10.jacobian(q))
    with pytest.raises(ValueError, match=r"J: expected shape \(3, 6\)"):
        f(np.zeros(6), np.zeros(3), np.zeros(3), np.zeros((6, 3)))
    with pytest.raises(ValueError, match="alpha"):
        lyapac.LyapunovFilter(ur10, 0.002, np.eye(3), np.eye(6), alpha=2.0)
