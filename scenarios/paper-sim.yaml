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
  # the centre). lyapac's reading (DESIGN.md): x_d(t) = c + a_sin sin(wt) + a_cos cos(wt), a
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
controllers: [ac-lyapunov, ac-gradient, ac-combined, clik, dls]
actor_critic:
  hidden_units: 6           # Sec. IV-A: h = 6 (actor and critic)
  activation: sigmoid       # Sec. IV-A
  actor_learning_rate: 0.01 # Sec. IV-A
  critic_learning_rate: 0.01  # lyapac: gradient law only (not in the paper)
  critic_law: lyapunov      # Sec. III (eq. 19, eq. 20), consistent reading (DESIGN.md)
  lyapunov_realization: joint
  lyapunov_scaling: consistent
  xi: 10                    # Sec. IV-A: Xi = 10
  init_weight_range: [-0.1, 0.1]  # lyapac: the paper gives no range
clik:
  gain_1_s: 5               # lyapac baseline: resolved-rate CLIK gain
dls:
  gain_1_s: 5               # lyapac baseline
  damping_m: 0.05           # lyapac baseline: damping
