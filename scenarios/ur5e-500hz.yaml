# A UR5e (e-Series) at its controller's 500 Hz: the paper's controller on a smaller arm, with a
# reference well inside the UR5e's 850 mm reach. Values not from the paper say why they were chosen.
name: ur5e-500hz
description: "UR5e at 500 Hz (T = 2 ms): a 0.1 m horizontal circle in front of the arm"
seed: 1
duration_s: 20
sample_time_s: 0.002        # 500 Hz, the e-Series RTDE / servo rate
verify_samples: 100000
robot:
  model: ur5e               # DH, ranges and speeds of ur10/model.cc (UR's published values)
  frame: base               # the UR controller's base frame (RTDE actual_TCP_pose)
  speed_limit_mode: clamp   # UR5e: 180 deg/s on every joint
  # calibration: ur5e_calibration.yaml   # the arm's factory calibration (ur_calibration output)
# lyapac: a scenario for the arm: the command goes through the URScript wire (6 decimals) and
# speedj's ramp at 40 rad/s^2 (run-ur's default --speedj-accel), which the verified controller's
# filter and certificate bound (README "Actuator presets"). The paper's plant is `exact`.
plant:
  actuator: ideal
# lyapac: an elbow-up pose with the flange pointing down; FK gives the flange at
# [-0.492, -0.133, 0.488] m, 0.14 m from the reference's start.
initial_joint_positions_rad: [0, -1.5707963267948966, 1.5707963267948966, -1.5707963267948966, -1.5707963267948966, 0]
reference:
  # x_d(t) = c + a_sin sin(wt) + a_cos cos(wt): a horizontal circle of radius 0.1 m at z = 0.40 m,
  # centre 0.47 m from the base axis; its farthest point is 0.62 m from the shoulder, inside the
  # reach, and it stays 0.37 m from the base axis (away from the shoulder singularity).
  type: ellipse
  center_m: [-0.45, -0.133, 0.40]
  axis_sin_m: [0.1, 0, 0]
  axis_cos_m: [0, -0.1, 0]
  angular_speed_rad_s: 0.5  # 0.05 m/s along the circle
  phase_rad: 0
cost:
  Q: 10                     # as paper-sim (Sec. IV-A)
  R: 0.1
feedforward: jacobian_pinv
# lyapac: the verified controller by default; the paper's `ac` (ac-lyapunov) keeps its initial
# error here as in paper-sim (README "What the paper's controller does here"), so the report
# shows it next to ac-certified and the two baselines, which all converge within 1 s.
controller: ac-certified
controllers: [ac-lyapunov, ac-certified, clik, dls]
actor_critic:
  hidden_units: 6           # as paper-sim (Sec. IV-A)
  activation: sigmoid
  actor_learning_rate: 0.01
  critic_learning_rate: 0.01
  critic_law: lyapunov
  lyapunov_realization: joint
  lyapunov_scaling: consistent
  xi: 10
  init_weight_range: [-0.1, 0.1]
clik:
  gain_1_s: 5
dls:
  gain_1_s: 5
  damping_m: 0.05
ac_certified:
  alpha: 1.0e-4
  ball_radius_m: 5.0e-5
  # lyapac: the command changes by at most a_c T = 0.02 rad/s per period (the residual bound W of
  # the actuator below rests on it: W = (a_c T + 1e-6)^2 / (2 * 40) = 5.0e-6 rad).
  command_accel_rad_s2: 10
  feedback_gain_1_s: 3
  prior_speed_fraction: 0.95
