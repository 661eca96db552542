# Does the optimum satisfy u = u_d - T R^-1 lambda(k+1) (eq. 12) off the speed limits? Which index?
from common import *
for name in ("sim", "exp"):
    S = Setup(name, 5.0)
    o = np.load("opt_%s_5.npz" % name)
    u, lam = o["u"], o["costate"]
    Rinv = np.linalg.inv(S.R)
    unsat = ~(np.abs(u) >= S.qd_max * (1 - 1e-6)).any(axis=1)
    for sh in (0, 1):
        ks = np.arange(0, S.N - 1)
        pred = S.u_d[ks] - S.T * (lam[ks + sh] @ Rinv.T)
        err = np.linalg.norm(pred - u[ks], axis=1)[unsat[ks]]
        pred2 = S.u_d[ks] + S.T * (lam[ks + sh] @ Rinv.T)
        err2 = np.linalg.norm(pred2 - u[ks], axis=1)[unsat[ks]]
        print(name, "shift", sh, "max|u - (u_d - T R^-1 lam)| %.3e  (+ sign %.3e)  |u| scale %.2f" % (err.max(), err2.max(), np.abs(u).max()))
