"""Rebuild a fitted cand_c.py policy from its npz (A, args, centers): the same features and prior."""
import json
import numpy as np
from common import pinv


def build(npz, S):
    d = np.load(npz)
    A = d["A"]; a = json.loads(str(d["args"])); centers = d["centers"]
    w = S.s.reference.angular_speed_rad_s
    lo, hi = ([float(x) for x in a["gate"].split(",")] if a["gate"] else (None, None))

    def gate(e):
        if lo is None:
            return 1.0
        return min(1.0, max(0.0, (np.linalg.norm(e) - lo) / (hi - lo)))

    def features(k, q, e):
        ph = w * k * S.T
        trig = np.concatenate([np.sin(q[:5]), np.cos(q[:5]), [np.sin(ph), np.cos(ph)]])
        ne = np.linalg.norm(e)
        if a["feat"] == "eonly":
            return np.concatenate([e, e * ne, np.outer(e, e).ravel()]) * gate(e)
        if "nophase" in a["feat"]:
            trig = trig[:10]
        if "gated" in a["feat"]:
            f = [e, e * ne, ne * trig, np.outer(e, trig).ravel()]
        else:
            f = [np.ones(1), e, e * ne, trig, np.outer(e, trig).ravel()]
        if "rbf" in a["feat"]:
            rb = np.exp(-0.5 * ((centers - q[:5]) ** 2).sum(axis=1) / a["rbf_width"] ** 2)
            f += ([ne * rb] if "gated" in a["feat"] else [rb]) + [np.outer(e, rb).ravel()]
        return np.concatenate(f) * gate(e)

    def prior(k, q, e, G, J):
        if a["prior"] == "scaled":
            Jp = pinv(J); ud = Jp @ G / S.T; fb = Jp @ (a["K"] * e); sc = 1.0
            for j in range(6):
                room = 0.95 * S.qd_max[j] - abs(ud[j]); need = abs(fb[j])
                if room <= 0: sc = 0.0; break
                if need > room: sc = min(sc, room / need)
            return ud + sc * fb
        if a["prior"] == "sqrt":
            wv, V = np.linalg.eigh(J @ J.T)
            return pinv(J) @ G / S.T + a["K"] * np.sqrt(S.Q[0, 0] / S.R[0, 0]) * (J.T @ (V @ ((V.T @ e) / np.sqrt(wv))))
        return pinv(J) @ (G / S.T + a["K"] * e)

    def policy(k, q, e, G, J, S_):
        u = prior(k, q, e, G, J)
        g = gate(e)
        if g > 0:
            u = u + A @ features(k, q, e)
        return u

    def prior_only(k, q, e, G, J, S_):
        return prior(k, q, e, G, J)
    return policy, prior_only, a
