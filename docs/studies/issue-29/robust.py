"""Generalisation: the policies fitted at the scenario's start, run from perturbed starts
q0 + N(0, sigma^2) (q1..q5), against the multi-start optimum of lyapac.gap from that start (H = 5 s)."""
from common import *
import polmod, argparse
ap = argparse.ArgumentParser(); ap.add_argument("npz"); ap.add_argument("--sigma", type=float, default=0.05); ap.add_argument("--n", type=int, default=4)
ap.add_argument("--H", type=float, default=5.0)
a = ap.parse_args()
name = "sim" if "_sim_" in a.npz else "exp"
base = Setup(name, a.H)
rng = np.random.default_rng(7)
for i in range(a.n):
    q0 = base.q0 + a.sigma * rng.standard_normal(6) * np.array([1, 1, 1, 1, 1, 0])
    ov = ["initial_joint_positions_rad=[%s]" % ",".join("%.17g" % v for v in q0)]
    S = Setup(name, a.H, overrides=ov)
    assert np.allclose(S.q0, q0)
    t0 = time.time()
    g = lyapac.gap(S.s, horizon_s=a.H, controllers=["clik", "ac-certified"], threads=1, ipopt_check=False)
    opt = g["optimal_cost"]
    pol, pri, _ = polmod.build(a.npz, S)
    filt = lyapac.make_controller(S.s, "ac-certified").lyapunov_filter
    o = S.rollout(lambda k, q, e, G, J, S_: np.asarray(filt(pol(k, q, e, G, J, S_), e, G, J)["u"]))
    op = S.rollout(lambda k, q, e, G, J, S_: np.asarray(filt(pri(k, q, e, G, J, S_), e, G, J)["u"]))
    print("start %d |dq0|=%.3f opt %.2f (%.1f s): learned+filter gap %.2f %% t1cm %.3f | prior+filter gap %.2f %% | ac-certified (C++) gap %.2f %% | clik %.2f %%" % (
        i, np.linalg.norm(q0 - base.q0), opt, time.time() - t0, 100 * (o["cost"] / opt - 1), o["time_to_1cm_s"], 100 * (op["cost"] / opt - 1),
        100 * g["controllers"]["ac-certified"]["relative_gap"], 100 * g["controllers"]["clik"]["relative_gap"]), flush=True)
