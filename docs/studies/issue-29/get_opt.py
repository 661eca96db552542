# Solve the ground-truth problem (Riccati) from zero and from ac-certified's run; keep the best; save npz.
from common import *
OPTC = load_opt()
for name in ("sim", "exp"):
    for H in (5, 20):
        S = Setup(name, float(H))
        best = None
        starts = {"zero": None}
        r = lyapac.simulate(S.s, controller="ac-certified", duration_s=float(H))
        starts["ac-certified"] = r["u"]
        for sn, u0 in starts.items():
            t0 = time.time()
            sol = lyapac.solve(S.p, "riccati", initial_u=u0)
            print(name, H, sn, sol["status"], "%.9f" % sol["cost"], sol.get("iterations"), "%.2fs" % (time.time() - t0))
            if sol["status"] == "optimal" and (best is None or sol["cost"] < best["cost"]):
                best = sol
        print(name, H, "best %.9f  gap.json optimum %.9f rel %.1e" % (best["cost"], OPTC[(name, H)], best["cost"] / OPTC[(name, H)] - 1))
        print("  keys", [k for k in best.keys()])
        arr = {k: np.asarray(v) for k, v in best.items() if isinstance(v, np.ndarray)}
        np.savez("opt_%s_%d.npz" % (name, H), **arr)
