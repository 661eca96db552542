"""Sum of psi (own u_d = J+ G / T, as simulate's psi) over [30, 60] s of 60 s runs, with the filter:
the learned candidate (its gate is closed there, so it equals its prior), the prior u_d + s J+ K e
at several K, and lyapac.simulate's ac-certified / ac-certified-prior for reference."""
from common import *
import polmod, sys
PAIRS = [("sim", "cand_c_sim_poly+rbf_scaledK3_pert.npz"), ("exp", "cand_c_exp_poly+rbf_scaledK3_pert.npz")]
if len(sys.argv) > 1:
    PAIRS = [("sim" if "_sim_" in f else "exp", f) for f in sys.argv[1:]]
for name, npz in PAIRS:
    S = Setup(name, 60.0)
    filt = lyapac.make_controller(S.s, "ac-certified").lyapunov_filter
    k30 = int(30 / S.T)
    for c in ("ac-certified", "ac-certified-prior"):
        r = lyapac.simulate(S.s, controller=c, duration_s=60.0)
        print(name, "lyapac.simulate %-19s sum psi[30,60] %.4e  max|e|[30,60] %.3e" % (c, r["psi"][k30:].sum(), r["e_norm"][k30:].max()), flush=True)
    pol, pri, _ = polmod.build(npz, S)
    cands = [("learned(K=3 prior, gated)", pol)]
    for K in ((3.0, 10.0, 30.0, 100.0) if len(sys.argv) == 1 else ()):
        def mk(K):
            def p(k, q, e, G, J, S_):
                Jp = pinv(J); ud = Jp @ G / S.T; fb = Jp @ (K * e); sc = 1.0
                for j in range(6):
                    room = 0.95 * S.qd_max[j] - abs(ud[j]); need = abs(fb[j])
                    if room <= 0: sc = 0.0; break
                    if need > room: sc = min(sc, room / need)
                return ud + sc * fb
            return p
        cands.append(("prior K=%g" % K, mk(K)))
    for lab, p in cands:
        t0 = time.time()
        psis = []
        def fp(k, q, e, G, J, S_):
            return np.asarray(filt(p(k, q, e, G, J, S_), e, G, J)["u"])
        o = S.rollout(fp, record=True)
        # own psi over [30, 60]
        tot = 0.0
        for k in range(k30, S.N):
            q = o["q"][k]; J = S.m.jacobian(q); e = o["e"][k]; G = S.x_d[k + 1] - S.x_d[k]
            ue = pinv(J) @ G / S.T - o["u"][k]
            tot += 0.5 * (e @ S.Q @ e + ue @ S.R @ ue)
        print(name, "python %-26s sum psi[30,60] %.4e  max|e|[30,60] %.3e  (%.0f s)" % (lab, tot, np.linalg.norm(o["e"][k30:], axis=1).max(), time.time() - t0), flush=True)
