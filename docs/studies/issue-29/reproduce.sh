#!/bin/sh
# Study 29: reproduces every number of the report, one process at a time, nice 19, 1 thread.
# Run from the repository root: it links this build (CLI, Python module, scenarios) into /tmp/study29.
set -e
# Layout: /tmp/study29 with bin/lyapac, py/ and scenarios/ from this repository's build (run from
# the repository root after `bash scripts/build.sh release`); the scripts read /tmp/study29.
R=$(pwd)
mkdir -p /tmp/study29/bin /tmp/study29/runs
cp docs/studies/issue-29/*.py /tmp/study29/ 2>/dev/null || true
ln -sfn "$R/build/release/cli/lyapac" /tmp/study29/bin/lyapac
ln -sfn "$R/build/release/python" /tmp/study29/py
ln -sfn "$R/scenarios" /tmp/study29/scenarios
cd /tmp/study29
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 PYTHONPATH=/tmp/study29/py
P="nice -n 19 /usr/bin/python3"
# 1. today's gaps (CLI) and the best-known optima
for s in sim experiment; do
  nice -n 19 ./bin/lyapac gap scenarios/paper-$s.yaml --horizon-s 5 --controllers ac-certified,ac-certified-prior,clik --threads 1 --out runs/gap-$s-5 > runs-gap-$s-5.log 2>&1
  nice -n 19 ./bin/lyapac gap scenarios/paper-$s.yaml --horizon-s 20 --controllers ac-certified,ac-certified-prior,ac-certified-filter,clik --threads 1 --out runs/gap-$s-20 > runs-gap-$s-20.log 2>&1
done
# 2. rollout checks, optimal trajectories, their structure
$P check_rollout.py > check_rollout.log 2>&1          # Python rollout vs simulate (clik), 1e-15
$P check_prior_filter.py > check_prior_filter.log 2>&1  # Python rollout + LyapunovFilter vs ac-certified-prior
$P get_opt.py > get_opt.log 2>&1                      # opt_{sim,exp}_{5,20}.npz (Riccati, = gap.json optimum)
$P analyze_opt.py > analyze_opt.log 2>&1
$P check_costate.py > check_costate.log 2>&1          # u(k) = u_d(k) - T R^-1 costate[k]
# 3. time_to_1cm <= t1 constrained plans (upper bounds of the constrained optimum)
$P constrained_bound.py --names sim > constrained_bound_sim.log 2>&1
$P constrained_bound.py --names exp --t1 2.0 --wt 2e5,3e5,5e5 --qb 80,128 > constrained_bound_exp2.log 2>&1
$P constrained_bound.py --names exp --t1 2.0 --wt 2e5 --qb 128 > constrained_bound_exp3.log 2>&1
cp constr_exp_20.npz constr_exp_20_t2.0.npz
$P constrained_bound.py --names exp --t1 1.9 --wt 2e5 --qb 128 > constrained_bound_exp_t1.9.log 2>&1
cp constr_exp_20.npz constr_exp_20_t1.9.npz
# 4. candidates (a), (b): no training
$P cand_ab.py --H 5 > cand_ab_5.log 2>&1
$P cand_ab.py --H 20 > cand_ab_20.log 2>&1
# 5. candidate (c)/(d): fitted to the ground truth's co-state (eq. 12), perturbed-state labels
C="--prior scaled --K 3 --gate 0.002,0.01 --dagger 0 --ridge 1e-8 --warm nominal --perturb 0.03,2,50,16"
$P cand_c.py --scn sim --label-h 4 --feat poly+rbf $C --tag _scaledK3_pert > cand_c_sim_scaledK3_pert.log 2>&1
$P cand_c.py --scn exp --label-h 8 --feat poly+rbf $C --tag _scaledK3_pert > cand_c_exp_scaledK3_pert.log 2>&1
$P cand_c.py --scn exp --label-h 8 --feat poly+rbf $C --t1cm 1.9 --wt 2e5 --qb 128 --tag _scaledK3_pert_t1.9 > cand_c_exp_scaledK3_pert_t1.9.log 2>&1
$P cand_c.py --scn exp --label-h 8 --feat poly+rbf $C --t1cm 2.0 --wt 2e5 --qb 128 --tag _scaledK3_pert_t1 > cand_c_exp_scaledK3_pert_t1.log 2>&1
for scn in "sim --label-h 4" "exp --label-h 8"; do
  n=$(echo $scn | cut -d' ' -f1)
  $P cand_c.py --scn $scn --feat poly $C --tag _scaledK3_pert_smallpoly > cand_c_${n}_poly_small.log 2>&1
  $P cand_c.py --scn $scn --feat eonly $C --tag _scaledK3_pert > cand_c_${n}_eonly.log 2>&1
done
# 6. filter, time_to_1cm, generalisation, sum psi [30, 60] s
$P eval_cands.py cand_c_sim_poly+rbf_scaledK3_pert.npz cand_c_exp_poly+rbf_scaledK3_pert.npz cand_c_exp_poly+rbf_scaledK3_pert_t1.npz cand_c_exp_poly+rbf_scaledK3_pert_t1.9.npz > eval_cands_scaled.log 2>&1
for f in cand_c_sim_poly+rbf_scaledK3_pert.npz cand_c_exp_poly+rbf_scaledK3_pert.npz cand_c_sim_eonly_scaledK3_pert.npz cand_c_exp_eonly_scaledK3_pert.npz; do
  $P robust.py $f --sigma 0.05 --n 4 > robust_$(basename $f .npz).log 2>&1
done
$P track_window.py > track_window.log 2>&1
$P track_window.py cand_c_exp_poly+rbf_scaledK3_pert_t1.9.npz cand_c_sim_eonly_scaledK3_pert.npz > track_window_extra.log 2>&1
