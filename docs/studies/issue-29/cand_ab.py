# Candidates (a) CLIK/prior gain scan and (b) state-dependent "square-root LQR" gain, no training.
# (a)  u = J+ (G/T + K e)                               [own u_d]
# (a') u = u_dfix + J+ (G/T - J u_dfix + K e)          [the gap's fixed u_d, min-norm deviation]
# (b)  u = J+ G/T + c sqrt(Q/r) J' (J J')^-1/2 e        [continuous-time LQR per singular direction]
# (b') same around u_dfix
# all clipped per joint to the speed limits (as clamp mode does).
from common import *
import argparse
ap = argparse.ArgumentParser(); ap.add_argument("--H", default="5,20"); a = ap.parse_args()
OPTC = load_opt()

def msqrt_inv(JJ):
    w, V = np.linalg.eigh(JJ)
    return V @ np.diag(w ** -0.5) @ V.T

def pol_a(K, fixed):
    def f(k, q, e, G, J, S):
        Jp = pinv(J)
        if fixed:
            ud = S.u_d[k]
            return ud + Jp @ (G / S.T - J @ ud + K * e)
        return Jp @ (G / S.T + K * e)
    return f

def pol_b(c, fixed):
    def f(k, q, e, G, J, S):
        r = S.R[0, 0]; qq = S.Q[0, 0]
        Jp = pinv(J)
        fb = c * np.sqrt(qq / r) * (J.T @ (msqrt_inv(J @ J.T) @ e))
        if fixed:
            ud = S.u_d[k]
            return ud + Jp @ (G / S.T - J @ ud) + fb
        return Jp @ G / S.T + fb
    return f

rows = []
for H in [float(h) for h in a.H.split(",")]:
    for name in ("sim", "exp"):
        S = Setup(name, H)
        opt = OPTC[(name, int(H))]
        for fam, mk, pars in (("a", pol_a, (0.5, 1, 1.5, 2, 3, 5, 8)), ("b", pol_b, (0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 3.0))):
            for fixed in (False, True):
                for p in pars:
                    o = S.rollout(mk(p, fixed))
                    g = o["cost"] / opt - 1
                    rows.append((name, H, fam + ("'" if fixed else ""), p, o["cost"], g, o["time_to_1cm_s"]))
                    print("%s H=%4.1f %-3s par=%5.2f cost %9.3f gap %7.2f %%  t_1cm %.3f  clamped %d" % (name, H, fam + ("'" if fixed else ""), p, o["cost"], 100 * g, o["time_to_1cm_s"], o["clamped_steps"]), flush=True)
json.dump(rows, open("cand_ab_%s.json" % a.H.replace(",", "_"), "w"))
