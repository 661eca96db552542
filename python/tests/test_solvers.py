"""lyapac.TrackingProblem and lyapac.solve (Riccati interior point, Ipopt)."""
import numpy as np
import pytest

import lyapac


def small_problem(ur10, N=40, **kw):
    q0 = np.array([0.1, -1.2, 1.3, -1.6, -1.57, 0.3])
    x0 = ur10.position(q0)
    x_d = x0 + np.outer(np.linspace(0, 1, N + 1), [0.02, -0.01, 0.015])
    return lyapac.TrackingProblem(ur10, 0.002, 10 * np.eye(3), 0.1 * np.eye(6), q0, x_d, **kw)


def test_problem_from_arrays_riccati_and_ipopt_agree(ur10):
    p = small_problem(ur10, enforce_speed_limits=True)
    r = lyapac.solve(p, "riccati")
    i = lyapac.solve(p, "ipopt")
    assert r["converged"] and i["converged"]
    assert r["u"].shape == (40, 6) and r["q"].shape == (41, 6)
    # both tolerances (riccati 1e-9 stationarity, ipopt 1e-10) give costs within ~1e-8 relative
    assert abs(r["cost"] - i["cost"]) <= 1e-7 * abs(i["cost"])
    assert p.cost(r["u"]) == r["cost"]


def test_rollout_and_reduced_gradient(ur10):
    p = small_problem(ur10)
    u = np.zeros((p.horizon, 6))
    q = p.rollout(u)
    assert q.shape == (41, 6) and np.array_equal(q[0], p.q0)
    V, g = p.reduced_gradient(u)
    assert V == p.cost(u) and g.shape == (40, 6)
    assert p.stage_costs(u).shape == (41,)
    r = lyapac.solve(p, "riccati", initial_u=u, options={"tol": 1e-10})
    _, g_opt = p.reduced_gradient(r["u"])
    assert np.max(np.abs(g_opt)) < 1e-8


def test_scenario_problem_is_the_gaps(paper_sim):
    p = lyapac.tracking_problem(paper_sim, 50)
    assert p.horizon == 50 and p.x_d.shape == (51, 3) and p.u_d.shape == (50, 6)
    r = lyapac.solve(p)
    assert r["status"] in ("optimal", "acceptable")


def test_problem_bad_input_names_field(ur10):
    with pytest.raises(ValueError, match=r"x_d: expected shape \(n, 3\)"):
        lyapac.TrackingProblem(ur10, 0.002, np.eye(3), np.eye(6), np.zeros(6), np.zeros((5, 2)))
    with pytest.raises(ValueError, match=r"u_d: expected shape \(4, 6\)"):
        lyapac.TrackingProblem(ur10, 0.002, np.eye(3), np.eye(6), np.zeros(6), np.zeros((5, 3)),
                               u_d=np.zeros((3, 6)))
    with pytest.raises(ValueError, match="R"):
        lyapac.TrackingProblem(ur10, 0.002, np.eye(3), -np.eye(6), np.zeros(6), np.zeros((5, 3)))


def test_solve_bad_backend_and_option(ur10):
    p = small_problem(ur10, N=5)
    with pytest.raises(ValueError, match="options.tolerance: unknown riccati option"):
        lyapac.solve(p, "riccati", options={"tolerance": 1e-9})
    with pytest.raises(ValueError, match="options.max_iter: expected"):
        lyapac.solve(p, "ipopt", options={"max_iter": "many"})
    with pytest.raises(ValueError, match="klopt"):
        lyapac.solve(p, "klopt")
    with pytest.raises(ValueError, match=r"u: expected shape \(5, 6\)"):
        lyapac.solve(p, initial_u=np.zeros((4, 6)))
