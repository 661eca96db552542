"""Shared helpers of study 29: scenario, fixed u_d (the gap's), Python rollout of
q(k+1) = q(k) + T u(k) with the scenario's psi."""
import os, sys, time, json
import numpy as np

sys.path.insert(0, "/tmp/study29/py")
import lyapac  # noqa: E402

SCN = {"sim": "/tmp/study29/scenarios/paper-sim.yaml",
       "exp": "/tmp/study29/scenarios/paper-experiment.yaml"}
OPT = {}  # filled from gap.json's best known optimum


class Setup:
    def __init__(self, name, H, overrides=()):
        self.name = name
        self.s = lyapac.load_scenario(SCN[name], overrides=list(overrides))
        self.m = self.s.model
        self.T = self.s.sample_time_s
        self.Q = np.array(self.s.Q)
        self.R = np.array(self.s.R)
        self.N = int(round(H / self.T))
        self.p = lyapac.tracking_problem(self.s, self.N)
        self.x_d = np.array(self.p.x_d)          # (N+1, 3)
        self.u_d = np.array(self.p.u_d)          # (N, 6), the gap's fixed u_d
        self.q0 = np.array(self.p.q0)
        self.qd_max = np.array(self.m.qd_max)
        ac = self.s.options("ac_certified")
        self.ac = ac

    def rollout(self, policy, clamp="clip", N=None, record=False, u_fixed=None):
        """policy(k, q, e, G, J, S) -> u (6,).  Returns dict with cost (fixed u_d, as gap),
        own_cost (u_d = J+ G / T along own states, as simulate), arrays if record."""
        N = self.N if N is None else N
        T, Q, R = self.T, self.Q, self.R
        q = self.q0.copy()
        cost = 0.0
        own = 0.0
        qs = np.zeros((N + 1, 6)); us = np.zeros((N, 6)); es = np.zeros((N, 3))
        psis = np.zeros(N)
        qs[0] = q
        nclamp = 0
        for k in range(N):
            x = self.m.position(q)
            J = self.m.jacobian(q)
            e = self.x_d[k] - x
            G = self.x_d[k + 1] - self.x_d[k]
            u = policy(k, q, e, G, J, self) if u_fixed is None else u_fixed[k]
            if clamp == "clip":
                uc = np.clip(u, -self.qd_max, self.qd_max)
            elif clamp == "scale":
                sc = np.max(np.abs(u) / self.qd_max)
                uc = u / sc if sc > 1 else u
            else:
                uc = u
            if np.any(uc != u):
                nclamp += 1
            u = uc
            ue = self.u_d[k] - u
            psi = 0.5 * (e @ Q @ e + ue @ R @ ue)
            cost += psi
            uown = np.linalg.pinv(J) @ G / T
            ueo = uown - u
            own += 0.5 * (e @ Q @ e + ueo @ R @ ueo)
            psis[k] = psi
            us[k] = u; es[k] = e
            q = q + T * u
            qs[k + 1] = q
        out = {"cost": cost, "own_cost": own, "clamped_steps": nclamp}
        en = np.linalg.norm(es, axis=1)
        above = np.nonzero(en >= 0.01)[0]
        out["time_to_1cm_s"] = (above[-1] + 1) * T if len(above) else 0.0
        if above.size and above[-1] == N - 1:
            out["time_to_1cm_s"] = float("inf")
        out["final_error_m"] = float(en[-1])
        if record:
            out.update(q=qs, u=us, e=es, psi=psis)
        return out


def pinv(J):
    return J.T @ np.linalg.inv(J @ J.T)


def clik(K):
    def pol(k, q, e, G, J, S):
        return pinv(J) @ (G / S.T + K * e)
    return pol


def load_opt():
    d = {}
    for sc, lab in (("sim", "sim"), ("experiment", "exp")):
        for H in (5, 20):
            f = "/tmp/study29/runs/gap-%s-%d/gap.json" % (sc, H)
            if os.path.exists(f):
                d[(lab, H)] = json.load(open(f))["optimal_cost"]
    return d
