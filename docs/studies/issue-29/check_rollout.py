# Check the Python rollout against lyapac.simulate (own cost) and TrackingProblem.cost (gap cost).
from common import *
for name in ("sim", "exp"):
    S = Setup(name, 5.0)
    ref = lyapac.make_reference(S.s)
    print(name, "x_d vs make_reference max diff", max(np.abs(ref(k * S.T) - S.x_d[k]).max() for k in range(0, S.N + 1, 97)))
    r = lyapac.simulate(S.s, controller="clik", duration_s=5.0)
    for cl in ("clip", "scale"):
        t0 = time.time()
        o = S.rollout(clik(S.s.options("clik")["gain_1_s"]), clamp=cl, record=True)
        dt = time.time() - t0
        print(name, cl, "own %.10f sim %.10f rel %.2e | gap-cost %.10f problem.cost(sim u) %.10f rel %.2e | max|u-u_sim| %.2e | t1cm %.3f sim %.3f | %.2fs" % (
            o["own_cost"], r["psi"].sum(), o["own_cost"] / r["psi"].sum() - 1,
            o["cost"], S.p.cost(r["u"]), o["cost"] / S.p.cost(r["u"]) - 1,
            np.abs(o["u"] - r["u"]).max(), o["time_to_1cm_s"], r["summary"]["time_to_1cm_s"], dt))
