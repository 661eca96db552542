# The paper's simulation study (Sec. IV-A, Fig. 1). Every value says where it comes from.
name: paper-sim
description: "Gazebo simulation of Sec. IV-A: UR10, T = 2 ms, h = 6, from the outstretched arm"
seed: 1                     # lyapac: fixes the weight initialisation (paper: "randomly in a range")
duration_s: 20              # Fig. 1 time axis spans 20 s
sample_time_s: 0.002        # Sec. IV-A: "discretization time step ... 2ms"
verify_samples: 100000      # lyapac: size of the verification sweep a report runs
robot:
  model: ur10               # Sec. IV: UR10 (CB3), DH of ur-interface.md §5.1
  # The paper's figures use ROS base_link (Gazebo): its q = 0 start [1.18, 0.16, 0.05] m has
  # x > 0. lyapac's FK at q = 0 in base_link is [1.1843, 0.2561, 0.0116] m (flange); the paper's
  # y matches the wrist-3 origin (0.1639) and its z matches no DH frame.
  frame: base_link
  speed_limit_mode: clamp   # lyapac: saturate at the UR limits (120/180 deg/s), counted
initial_joint_positions_rad: [0, 0, 0, 0, 0, 0]   # Sec. IV-C: "initialize from [0,0,0,0,0,0] rad"
reference:
  # Sec. IV-A: "initializes at [0, -0.3, 0.75] m ... ellipse centered at [0, 0, 1.0075] m,
  # radius 0.3 m ... 0.2 rad/s". These do not describe one circle (the start is 0.395 m from
  # the centre). lyapac's reading (docs/design.md "Scenarios from the paper"): x_d(t) = c + a_sin sin(wt) + a_cos cos(wt), a
  # planar ellipse whose top view is the 0.3 m circle and which starts at [0, -0.3, 0.75].
  type: ellipse
  center_m: [0, 0, 1.0075]
  axis_sin_m: [0.3, 0, 0]
  axis_cos_m: [0, -0.3, -0.2575]
  angular_speed_rad_s: 0.2
  phase_rad: 0
cost:
  Q: 10                     # Sec. IV-A: Q = 10 I3
  R: 0.1                    # Sec. IV-A: R = 0.1 I6
# (eq. 9): u_d = g_d^-1 dx_d with g_d = T J(k) (the paper's G = g_d u_d). With this rule
# G - G_d = 0 away from singularities, so the Lyapunov critic law (eq. 28) does not move the critic.
feedforward: jacobian_pinv
controller: ac
controllers: [ac-lyapunov, ac-gradient, ac-combined, ac-certified, ac-certified-filter, ac-certified-prior, clik, dls]
actor_critic:
  hidden_units: 6           # Sec. IV-A: h = 6 (actor and critic)
  activation: sigmoid       # Sec. IV-A
  actor_learning_rate: 0.01 # Sec. IV-A
  critic_learning_rate: 0.01  # lyapac: gradient law only (not in the paper)
  critic_law: lyapunov      # Sec. III (eq. 19, eq. 20), consistent reading (docs/design.md)
  lyapunov_realization: joint
  lyapunov_scaling: consistent
  xi: 10                    # Sec. IV-A: Xi = 10
  init_weight_range: [-0.1, 0.1]  # lyapac: the paper gives no range
clik:
  gain_1_s: 5               # lyapac baseline: resolved-rate CLIK gain
dls:
  gain_1_s: 5               # lyapac baseline
  damping_m: 0.05           # lyapac baseline: damping
# lyapac: the verified controller (controller/certified.h, controller/lyapunov_filter.h), not in
# the paper. V(k+1) <= (1 - alpha) V(k) outside the ball; the filter needs no tuning beyond these.
ac_certified:
  alpha: 1.0e-4             # lyapac: decrease per step outside the ball (feasible up to E)
  ball_radius_m: 5.0e-5     # lyapac: rho_b, the certified radius r
  feedback_gain_1_s: 3      # lyapac: K of the actor's prior J+ K e (gap/convergence trade-off)
  prior_speed_fraction: 0.95
# lyapac: the region `lyapac certify` proves over. The joint box holds the ac-certified runs
# (q2..q5 hull + 0.1 rad; the proof does not depend on q1, q6). The box contains singular
# configurations, so the certified region is the union of the branch-and-bound leaves on which
# sigma_min(J_pos) >= s is proved; leaves are refined where the runs pass.
certificate:
  joint_box_rad: [[-6.283185307179586, 6.283185307179586], [-1.55, 0.1], [-1.75, 0.2], [-0.1, 1.35], [-1.6, 0.1], [-6.283185307179586, 6.283185307179586]]
  sigma_min_m: 0.1          # lyapac: s; the runs keep sigma_min >= 0.118 (sim) / 0.14 (experiment)
  error_max_m: 2.0          # lyapac: E; the far starts are 1.50 m (sim) and 1.25 m (experiment)
