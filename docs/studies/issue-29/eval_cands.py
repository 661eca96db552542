"""Evaluate fitted policies: gap at H = 5 / 20 s without and with ac-certified's Lyapunov filter
(lyapac.make_controller(s, 'ac-certified').lyapunov_filter), filter flags, time_to_1cm over 20 s,
and sum psi over [30, 60] s (own u_d, as simulate's psi) with the filter."""
from common import *
import polmod, argparse
ap = argparse.ArgumentParser(); ap.add_argument("npz", nargs="+"); ap.add_argument("--long", action="store_true")
a = ap.parse_args()
OPTC = load_opt()
BITS = {"active": 1, "box": 2, "constraint": 4, "infeasible": 8, "in_ball": 16}


def with_filter(pol, filt, stats):
    def f(k, q, e, G, J, S):
        uh = pol(k, q, e, G, J, S)
        r = filt(uh, e, G, J)
        fl = int(r["flags"])
        for n, b in BITS.items():
            if fl & b:
                stats[n] = stats.get(n, 0) + 1
        if fl & 4:
            stats.setdefault("constraint_steps", []).append(k)
        stats["max_du"] = max(stats.get("max_du", 0.0), float(np.abs(np.asarray(r["u"]) - np.clip(uh, -S.qd_max, S.qd_max)).max()))
        return np.asarray(r["u"])
    return f


def sum_psi_window(S, pol, t0=30.0, t1=60.0):
    """own-u_d psi summed over [t0, t1) of a 60 s run (S must be a 60 s Setup)."""
    o = S.rollout(pol, record=True)
    # own psi per step: recompute from the record
    T = S.T; tot = 0.0
    for k in range(int(t0 / T), int(t1 / T)):
        q = o["q"][k]; J = S.m.jacobian(q); e = o["e"][k]; G = S.x_d[k + 1] - S.x_d[k]
        ue = np.linalg.pinv(J) @ G / T - o["u"][k]
        tot += 0.5 * (e @ S.Q @ e + ue @ S.R @ ue)
    return tot, o


for npz in a.npz:
    name = "sim" if "_sim_" in npz else "exp"
    print("==", npz, flush=True)
    for H in (5, 20):
        S = Setup(name, float(H))
        pol, pri, args = polmod.build(npz, S)
        filt = lyapac.make_controller(S.s, "ac-certified").lyapunov_filter
        for lab, p in (("learned", pol), ("prior", pri)):
            o = S.rollout(p)
            st = {}
            of = S.rollout(with_filter(p, filt, st))
            cs = st.pop("constraint_steps", [])
            print("  H=%2d %-8s no filter: gap %7.2f %% t1cm %s | filtered: gap %7.2f %% t1cm %s flags %s constraint-binding steps %s" % (
                H, lab, 100 * (o["cost"] / OPTC[(name, H)] - 1), o["time_to_1cm_s"], 100 * (of["cost"] / OPTC[(name, H)] - 1), of["time_to_1cm_s"],
                st, ("%d (t = %.3f..%.3f s)" % (len(cs), cs[0] * S.T, cs[-1] * S.T)) if cs else 0), flush=True)
    if a.long:
        S = Setup(name, 60.0)
        pol, pri, args = polmod.build(npz, S)
        filt = lyapac.make_controller(S.s, "ac-certified").lyapunov_filter
        for lab, p in (("learned", pol), ("prior", pri)):
            st = {}
            tot, o = sum_psi_window(S, with_filter(p, filt, st))
            st.pop("constraint_steps", None)
            print("  60 s filtered %-8s sum psi [30,60] s (own u_d) %.4e  max|e| [30,60] %.3e flags %s" % (lab, tot, np.linalg.norm(o["e"][15000:], axis=1).max(), st), flush=True)
