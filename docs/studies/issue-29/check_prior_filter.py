# Reproduce ac-certified-prior (u_d + s J+ K e, s = ScaleIntoRoom at 95 %, then the Lyapunov filter)
# in the Python rollout and compare with lyapac gap's / simulate's numbers.
from common import *
for name in ("sim", "exp"):
    S = Setup(name, 5.0)
    filt = lyapac.make_controller(S.s, "ac-certified").lyapunov_filter
    K = S.ac["feedback_gain_1_s"]; fr = S.ac["prior_speed_fraction"]
    def scale(base, add):
        s = 1.0
        for j in range(6):
            room = fr * S.qd_max[j] - abs(base[j]); need = abs(add[j])
            if room <= 0: return 0.0
            if need > room: s = min(s, room / need)
        return s
    def pol(k, q, e, G, J, S_):
        Jp = pinv(J); ud = Jp @ G / S.T; fb = Jp @ (K * e)
        return np.asarray(filt(ud + scale(ud, fb) * fb, e, G, J)["u"])
    o = S.rollout(pol, record=True)
    r = lyapac.simulate(S.s, controller="ac-certified-prior", duration_s=5.0)
    print(name, "python cost %.9f  gap-problem cost of simulate's u %.9f rel %.2e | own %.9f simulate %.9f rel %.2e | max|du| %.2e" % (
        o["cost"], S.p.cost(r["u"]), o["cost"] / S.p.cost(r["u"]) - 1, o["own_cost"], r["psi"].sum(), o["own_cost"] / r["psi"].sum() - 1, np.abs(o["u"] - r["u"]).max()))
