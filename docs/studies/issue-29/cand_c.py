"""Candidate (c)/(d): u = J+(G/T + K e) + A phi(e, q, phase), A fitted by ridge least squares to
the ground truth's optimal controls (Riccati, the gap's problem) on the optimal trajectory of the
scenario's start, then DAgger: roll the fitted policy out, re-solve the optimum from visited
states (same fixed u_d tail, warm start from the policy's own continuation and from zero), add
those optimal segments, refit.  Evaluate the closed-loop cost over H = 5 s and 20 s."""
from common import *
import argparse

ap = argparse.ArgumentParser()
ap.add_argument("--scn", default="sim")
ap.add_argument("--feat", default="poly")      # poly | rbf | poly+rbf
ap.add_argument("--K", type=float, default=3.0)
ap.add_argument("--dagger", type=int, default=4)
ap.add_argument("--label-h", type=float, default=5.0)
ap.add_argument("--every", type=int, default=50)
ap.add_argument("--seg", type=int, default=50)
ap.add_argument("--ridge", type=float, default=1e-6)
ap.add_argument("--nrbf", type=int, default=60)
ap.add_argument("--rbf-width", type=float, default=0.3)
ap.add_argument("--tag", default="")
ap.add_argument("--perturb", default="")   # "sigma_rad,n_per_state,every,t_end": labelled states around the nominal optimum
ap.add_argument("--pseg", type=int, default=10)
ap.add_argument("--warm", default="nominal")   # DAgger re-solve warm start: nominal (the optimum's continuation), policy, both (+zero)
ap.add_argument("--prior", default="clik")   # clik: J+(G/T + K e); sqrt: J+ G/T + K sqrt(Q/r) J'(JJ')^-1/2 e
ap.add_argument("--target", default="costate")   # costate: u_d - T R^-1 lambda (unclipped, eq. 12); u: the clipped optimal u
ap.add_argument("--gate", default="")   # "e_lo,e_hi": correction times clip((|e|-e_lo)/(e_hi-e_lo),0,1)
ap.add_argument("--t1cm", type=float, default=0.0)   # >0: labels from the deadline-constrained optimum
ap.add_argument("--wt", type=float, default=2e5)
ap.add_argument("--qb", type=float, default=80.0)
a = ap.parse_args()
OPTC = load_opt()
t_start = time.time()
S20 = Setup(a.scn, 20.0)
S5 = Setup(a.scn, 5.0)
w = S20.s.reference.angular_speed_rad_s
opt20 = dict(np.load("opt_%s_20.npz" % a.scn))
if a.t1cm > 0:
    f_ = "constr_%s_20_t%.1f.npz" % (a.scn, a.t1cm)   # written by constrained_bound.py (copied per deadline)
    opt20 = dict(np.load(f_ if os.path.exists(f_) else "constr_%s_20.npz" % a.scn))

centers = None
if "rbf" in a.feat:
    # RBF centres in (q1..q5) along the optimal 20 s trajectory, evenly in time
    idx = np.linspace(0, S20.N - 1, a.nrbf).astype(int)
    centers = opt20["q"][idx, :5]


def features(k, q, e, J, S):
    ph = w * k * S.T
    sq, cq = np.sin(q[:5]), np.cos(q[:5])
    trig = np.concatenate([sq, cq, [np.sin(ph), np.cos(ph)]])
    ne = np.linalg.norm(e)
    if a.feat == "eonly":   # the inputs of eq. 10/11: e only
        return np.concatenate([e, e * ne, np.outer(e, e).ravel()]) * gate(e)
    if "nophase" in a.feat:
        trig = trig[:10]
    if "gated" in a.feat:   # every feature vanishes at e = 0: the prior alone tracks
        f = [e, e * ne, ne * trig, np.outer(e, trig).ravel()]
    else:
        f = [np.ones(1), e, e * ne, trig, np.outer(e, trig).ravel()]
    if "rbf" in a.feat:
        d2 = ((centers - q[:5]) ** 2).sum(axis=1)
        rb = np.exp(-0.5 * d2 / a.rbf_width ** 2)
        f += ([ne * rb] if "gated" in a.feat else [rb]) + [np.outer(e, rb).ravel()]
    f = np.concatenate(f)
    if a.gate:
        f = f * gate(e)
    return f


def gate(e):
    if not a.gate:
        return 1.0
    lo, hi = [float(x) for x in a.gate.split(",")]
    return min(1.0, max(0.0, (np.linalg.norm(e) - lo) / (hi - lo)))


def scale_into_room(base, add, S, fr=0.95):
    s = 1.0
    for j in range(6):
        room = fr * S.qd_max[j] - abs(base[j]); need = abs(add[j])
        if room <= 0: return 0.0
        if need > room: s = min(s, room / need)
    return s


def prior(k, q, e, G, J, S):
    if a.prior == "scaled":   # ac-certified's prior: u_d + s J+ K e, s = ScaleIntoRoom(95 %)
        Jp = pinv(J); ud = Jp @ G / S.T; fb = Jp @ (a.K * e)
        return ud + scale_into_room(ud, fb, S) * fb
    if a.prior == "sqrt":
        wv, V = np.linalg.eigh(J @ J.T)
        return pinv(J) @ G / S.T + a.K * np.sqrt(S.Q[0, 0] / S.R[0, 0]) * (J.T @ (V @ ((V.T @ e) / np.sqrt(wv))))
    return pinv(J) @ (G / S.T + a.K * e)


A = None


def policy(k, q, e, G, J, S):
    u = prior(k, q, e, G, J, S)
    if A is not None:
        u = u + A @ features(k, q, e, J, S)
    return u


X, Y = [], []


def add_traj(S, k0, q, u, lam=None):
    """q (n+1, 6) states from step k0, u (n, 6) optimal controls, lam their co-states (row i pairs with u(i))."""
    if a.target == "costate" and lam is not None:
        u = S.u_d[k0:k0 + len(u)] - S.T * lam[:len(u)] @ np.linalg.inv(S.R).T
    for i in range(len(u)):
        k = k0 + i
        x = S.m.position(q[i]); J = S.m.jacobian(q[i])
        e = S.x_d[k] - x; G = S.x_d[k + 1] - S.x_d[k]
        if a.gate and gate(e) == 0.0:
            continue
        X.append(features(k, q[i], e, J, S))
        Y.append(u[i] - prior(k, q[i], e, G, J, S))


def fit():
    global A
    Xa, Ya = np.array(X), np.array(Y)
    sc = np.maximum(np.abs(Xa).max(axis=0), 1e-12)
    Xs = Xa / sc
    lhs = Xs.T @ Xs + a.ridge * len(Xs) * np.eye(Xs.shape[1])
    Ws = np.linalg.solve(lhs, Xs.T @ Ya)
    A = (Ws / sc[:, None]).T
    res = Ya - Xs @ Ws
    return np.sqrt((res ** 2).sum(axis=1).mean()), np.sqrt((Ya ** 2).sum(axis=1).mean())


def solve_from(S, k, qk, u_init, Nh, zero=True):
    k1 = int(round(a.t1cm / S.T))
    if a.t1cm > 0 and k < k1 - 25:
        Nh = k1 - k   # segment to the deadline with the terminal weight (constrained_bound.py)
        u_init = None if u_init is None else u_init[:Nh]
        P = lyapac.TrackingProblem(S.m, S.T, S.Q, S.R, qk, S.x_d[k:k + Nh + 1], S.u_d[k:k + Nh], Q_terminal=a.wt * np.eye(3),
                                   enforce_position_limits=True, enforce_speed_limits=True)
    elif a.t1cm > 0:
        P = lyapac.TrackingProblem(S.m, S.T, a.qb * S.Q, S.R, qk, S.x_d[k:k + Nh + 1], S.u_d[k:k + Nh],
                                   enforce_position_limits=True, enforce_speed_limits=True)
    else:
        P = lyapac.TrackingProblem(S.m, S.T, S.Q, S.R, qk, S.x_d[k:k + Nh + 1], S.u_d[k:k + Nh],
                                   enforce_position_limits=True, enforce_speed_limits=True)
    best = None
    for u0 in ((u_init, None) if zero else (u_init,)):
        sol = lyapac.solve(P, "riccati", initial_u=u0)
        if sol["status"] == "optimal" and (best is None or sol["cost"] < best["cost"]):
            best = sol
    return best


def evaluate(tag):
    out = {}
    for H, S in ((5, S5), (20, S20)):
        o = S.rollout(policy, record=(H == 20))
        out[H] = (o["cost"], o["cost"] / OPTC[(a.scn, H)] - 1, o["time_to_1cm_s"])
        if H == 20:
            traj = o
    print("  [%s] H=5 cost %.2f gap %.2f %% t1cm %.3f | H=20 cost %.2f gap %.2f %% t1cm %.3f  (%.0f s)" % (
        tag, out[5][0], 100 * out[5][1], out[5][2], out[20][0], 100 * out[20][1], out[20][2], time.time() - t_start), flush=True)
    return out, traj


# 1. behaviour cloning on the nominal optimum (20 s trajectory, t <= 16 s: no end effect)
kmax = int(16.0 / S20.T)
add_traj(S20, 0, opt20["q"][:kmax + 1], opt20["u"][:kmax], opt20.get("costate"))
opt5 = np.load("opt_%s_5.npz" % a.scn)
print("fit BC: rms residual %.4f of rms target %.4f, %d samples, %d features" % (*fit(), len(X), len(X[0])))
if a.perturb:
    sig, nper, pev, tend = a.perturb.split(",")
    sig, nper, pev, tend = float(sig), int(nper), int(pev), float(tend)
    rng = np.random.default_rng(1)
    Nh = int(round(a.label_h / S20.T))
    nps = 0
    for k in range(0, int(tend / S20.T), pev):
        for j in range(nper):
            qk = opt20["q"][k] + sig * rng.standard_normal(6) * np.array([1, 1, 1, 1, 1, 0.0])
            n = min(Nh, S20.N - k)
            sol = solve_from(S20, k, qk, opt20["u"][k:k + n], n, zero=False)
            nps += 1
            if sol is None:
                continue
            m = min(a.pseg, len(sol["u"]))
            add_traj(S20, k, sol["q"][:m + 1], sol["u"][:m], sol["costate"])
    print("perturbed labels: %d solves, %d samples, fit rms residual %.4f of %.4f (%.0f s)" % (nps, len(X), *fit(), time.time() - t_start), flush=True)
hist = []
res, traj = evaluate("BC")
hist.append(res)
As = [A.copy()]
Nh = int(round(a.label_h / S20.T))
nsolve = 0
for it in range(a.dagger):
    ks = list(range(0, int(18.0 / S20.T), a.every))
    for k in ks:
        n = min(Nh, S20.N - k)
        if n < 200:
            continue
        qk = traj["q"][k]
        if np.any(qk <= S20.m.q_min + 1e-3) or np.any(qk >= S20.m.q_max - 1e-3) or np.linalg.norm(traj["e"][k]) > 2.0:
            break   # the policy left the region: later states are not worth labelling yet
        if a.warm == "nominal":
            sol = solve_from(S20, k, qk, opt20["u"][k:k + n], n, zero=False)
        elif a.warm == "policy":
            sol = solve_from(S20, k, qk, traj["u"][k:k + n], n, zero=False)
        else:
            sol = solve_from(S20, k, qk, traj["u"][k:k + n], n)
        nsolve += 2
        if sol is None:
            continue
        m = min(a.seg, len(sol["u"]))
        add_traj(S20, k, sol["q"][:m + 1], sol["u"][:m], sol["costate"])
    print("DAgger %d: %d samples, fit rms residual %.4f of %.4f, %d solves" % (it + 1, len(X), *fit(), nsolve), flush=True)
    res, traj = evaluate("DAgger %d" % (it + 1))
    hist.append(res)
    As.append(A.copy())
best = min(range(len(hist)), key=lambda i: max(hist[i][5][1], hist[i][20][1]))
print("best iteration", best, hist[best], "train+eval time %.0f s" % (time.time() - t_start))
np.savez("cand_c_%s_%s%s.npz" % (a.scn, a.feat, a.tag), A=As[best], args=json.dumps(vars(a)), centers=centers if centers is not None else np.zeros(0), hist=np.array([[h[5][0], h[5][1], h[5][2], h[20][0], h[20][1], h[20][2]] for h in hist]))
