# Upper bound of the optimum subject to |e(t)| < 1 cm for t >= t1 (time_to_1cm <= t1):
# segment A [0, t1] with a terminal weight, segment B [t1, H] from q(t1) with Q scaled by qb;
# the concatenated u is scored with the true psi (TrackingProblem.cost of the gap's problem).
from common import *
OPTC = load_opt()
res = {}
import argparse
ap = argparse.ArgumentParser(); ap.add_argument("--names", default="sim,exp"); ap.add_argument("--t1", default="1.8,1.9"); ap.add_argument("--wt", default="1e4,1e5"); ap.add_argument("--qb", default="4,16,64")
a = ap.parse_args(); NAMES = a.names.split(","); T1S = [float(x) for x in a.t1.split(",")]; WTS = [float(x) for x in a.wt.split(",")]; QBS = [float(x) for x in a.qb.split(",")]
def seg(S, q0, k0, k1, Q, Qt, u0=None):
    P = lyapac.TrackingProblem(S.m, S.T, Q, S.R, q0, S.x_d[k0:k1 + 1], S.u_d[k0:k1], Q_terminal=Qt,
                               enforce_position_limits=True, enforce_speed_limits=True)
    sol = lyapac.solve(P, "riccati", initial_u=u0)
    return sol
for name in NAMES:
    for H in (5, 20):
        S = Setup(name, float(H))
        # sanity: the same problem from arrays reproduces the gap optimum
        o = np.load("opt_%s_%d.npz" % (name, H))
        P0 = lyapac.TrackingProblem(S.m, S.T, S.Q, S.R, S.q0, S.x_d, S.u_d, enforce_position_limits=True, enforce_speed_limits=True)
        print(name, H, "array problem cost(opt u) rel", P0.cost(o["u"]) / OPTC[(name, H)] - 1)
        best = None
        for t1 in T1S:
            k1 = int(round(t1 / S.T))
            for wt in WTS:
                A = seg(S, S.q0, 0, k1, S.Q, wt * np.eye(3), o["u"][:k1])
                if A["status"] != "optimal":
                    print("  A", t1, wt, A["status"]); continue
                qA = A["q"][-1]
                for qb in QBS:
                    B = seg(S, qA, k1, S.N, qb * S.Q, None, o["u"][k1:])
                    if B["status"] != "optimal":
                        print("  B", qb, B["status"]); continue
                    u = np.vstack([A["u"], B["u"]])
                    r = S.rollout(None, u_fixed=u, clamp="none", record=True)
                    en = np.linalg.norm(r["e"], axis=1)
                    c = S.p.cost(u)
                    t1cm = r["time_to_1cm_s"]
                    print("  t1=%.1f wt=%.0e qb=%4.0f cost %.3f gap %.2f %%  t_1cm %.3f  max|e| after 2s %.2e" % (
                        t1, wt, qb, c, 100 * (c / OPTC[(name, H)] - 1), t1cm, en[int(2 / S.T):].max()))
                    if t1cm <= 2.0 and (best is None or c < best[0]):
                        best = (c, t1, wt, qb)
                        np.savez("constr_%s_%d.npz" % (name, H), u=u, q=r["q"], costate=np.vstack([A["costate"], B["costate"]]))
        res[(name, H)] = best
        if best is None: print(name, H, "no candidate met t_1cm <= 2 s"); continue
        print(name, H, "BEST constrained (t_1cm<=2s):", best, "gap %.2f %%" % (100 * (best[0] / OPTC[(name, H)] - 1)))
