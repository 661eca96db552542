import sys
args = sys.argv[1:]
sys.argv = [sys.argv[0]] + args
exec(open("/tmp/study29/cand_c.py").read())
o = S20.rollout(policy, record=True)
en = np.linalg.norm(o["e"], axis=1)
oe = np.linalg.norm(S20.x_d[:-1] - np.array([S20.m.position(q) for q in opt20["q"][:-1]]), axis=1)
cum = np.cumsum(o["psi"])
for t in (0.1, 0.25, 0.5, 1, 1.5, 2, 3, 4, 5, 6, 8, 10, 12, 15, 19):
    k = int(t / S20.T); q = o["q"][k]
    print("t=%5.2f |e|=%.3e (opt %.3e) cum %.1f |dq|=%.3f q=%s  opt q=%s" % (t, en[k], oe[k], cum[k], np.linalg.norm(q - opt20["q"][k]), np.round(q, 2), np.round(opt20["q"][k], 2)))
