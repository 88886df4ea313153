# Torque-limit demo (docs/qp.md, "Demo: a T1 step under torque limits"): the Sim #2 step in task T1 only,
# x~_T1(0) = (-0.17 m, -0.24 m), all other tasks start at zero error; Table II Sim #2 gains; 4 s.
# Compares the FND-QP (W = Omega_d), the identity-metric QP (W = I) and the FND law with tau clipped.
#
# Torque limits, tau_max = -tau_min, by this rule (the numbers below are its result, 4 digits):
#   peak_j = max |tau_j| of the unconstrained FND run of this scenario
#          = (28.53 N, 14.48, 38.14, 50.79, 33.62, 8.266 Nm)       [sim.peak_torques(ctrl, sc, "fnd")]
#   g_j    = |gravity torque| at the pose the FND run ends in (the T1 goal)
#          = (0, 9.634, 21.73, 18.23, 7.970, 1.734)
#   tau_max_j = max(0.6 peak_j, 1.5 g_j)
# i.e. 60 % of the peak on J1, J4, J5, J6, and 100 % / 85 % on J2 / J3. Plain 0.6 peak_j cannot hold the
# goal pose (0.6 peak_2 = 8.69 Nm < g_2 = 9.63 Nm): every controller then lets the arm fall (docs/qp.md).
name: qp_step
description: "Torque limits: T1 step (Sim #2, T1 only) under torque limits max(0.6 peak FND, 1.5 g(goal)); FND-QP vs identity QP vs clipped FND"
robot:
  urdf: ../planar6.urdf
  tasks: ../tasks.yaml
duration: 4.0
control_period: 0.001
substeps: 4
initial:
  q: q_d0
reference:
  q_d0: q0
  initial_error:
    T1: [-0.17, -0.24]
gains:
  T1: {K: 150.0, D: 30.0}
  T2: {K: 40.0, D: 4.0}
  T3: {K: 80.0, D: 8.0}
  T4: {K: 100.0, D: 10.0}
  T5: {K: 25.0, D: 2.5}
controllers: [fnd_qp, identity_qp, fnd_clipped]
torque_limits:
  max: [17.12, 14.45, 32.59, 30.47, 20.17, 4.960]   # N (J1, prismatic rail), Nm (J2..J6); min = -max
