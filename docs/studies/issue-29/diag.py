# Diagnose a cand_c run: re-run BC fit and show where the H=20 rollout goes wrong.
import sys
sys.argv = [sys.argv[0], "--scn", "sim", "--feat", sys.argv[1] if len(sys.argv) > 1 else "poly", "--dagger", "0"]
exec(open("/tmp/study29/cand_c.py").read())
o = S20.rollout(policy, record=True)
en = np.linalg.norm(o["e"], axis=1)
for t in (0.5, 1, 1.5, 2, 3, 4, 5, 6, 8, 10, 12, 15, 19):
    k = int(t / S20.T); q = o["q"][k]; J = S20.m.jacobian(q)
    sv = np.linalg.svd(J, compute_uv=False)
    e = o["e"][k]
    corr = A @ features(k, q, e, J, S20)
    print("t=%5.1f |e|=%.3e smin=%.3f |corr|=%.3e q=%s  opt q=%s" % (t, en[k], sv[-1], np.linalg.norm(corr), np.round(q, 2), np.round(opt20["q"][k], 2)))
