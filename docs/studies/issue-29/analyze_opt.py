from common import *
for name in ("sim", "exp"):
    for H in (5, 20):
        S = Setup(name, float(H))
        o = np.load("opt_%s_%d.npz" % (name, H))
        q, u = o["q"], o["u"]
        r = S.rollout(None, u_fixed=u, record=True, clamp="none")
        en = np.linalg.norm(r["e"], axis=1)
        cum = np.cumsum(r["psi"])
        ue = S.u_d - u
        sat = (np.abs(u) >= S.qd_max * (1 - 1e-6)).any(axis=1)
        print("== %s H=%d cost %.4f (rollout) ; costate shape %s" % (name, H, r["cost"], o["costate"].shape))
        for t in (0.1, 0.25, 0.5, 1, 1.5, 2, 3, 4, 5, 10, 15, 19.9):
            k = int(t / S.T)
            if k >= S.N: continue
            print("  t=%5.2f |e|=%.4e cum=%.2f psi=%.3e |u-u_d|=%.3e  |u|inf/lim=%.2f  q=%s" % (
                t, en[k], cum[k], r["psi"][k], np.linalg.norm(ue[k]), np.max(np.abs(u[k]) / S.qd_max), np.round(q[k], 2)))
        print("  saturated steps", sat.sum(), "first/last", np.nonzero(sat)[0][[0, -1]] if sat.any() else None,
              "time_to_1cm", r["time_to_1cm_s"], "min |e| %.3e" % en.min(), "branch end", S.m.branch_of(q[-1]))
        # V monotone?
        V = 0.5 * np.einsum("ki,ij,kj->k", r["e"], S.Q, r["e"])
        inc = np.nonzero(V[1:] > (1 - S.ac["alpha"]) * V[:-1])[0]
        print("  steps where V(k+1) > (1-alpha)V(k):", len(inc), inc[:5], inc[-5:] if len(inc) else "")
