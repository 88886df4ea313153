# Torque-limit benchmark scenario (docs/qp.md, "Latency"): the Exp. #1 references (exp1_tracking.yaml)
# on the rigid model (no actuation chain, friction, noise or model error), under torque limits, for the
# closed-loop states that benchmarks/qp_latency.py replays through the embedded QP.
# Torque limits, tau_max = -tau_min, by the rule of robots/planar6/scenarios/qp_step.yaml with a floor:
#   tau_max_j = max(0.6 peak_j, 1.5 max_t |g_j(q(t))|, 0.1 Nm) over the unconstrained FND run of this file
#   peak = (19.19, 119.5, 56.90, 32.64, 24.59, 10.62, 18.86, 1.327, 2.782, 0.001,
#           28.76, 38.06, 11.65, 24.99, 1.355, 3.734, 0.001) Nm
#   max |g| = (0, 107.2, 55.29, 32.42, 23.75, 10.95, 18.19, 1.325, 2.727, 0,
#              27.56, 37.71, 10.32, 19.64, 1.430, 3.280, 0) Nm
# The gravity margin dominates on most joints (this run holds the arms up against gravity); in the
# closed-loop fnd_qp run a torque is at its limit in 25 % of the steps (benchmarks/qp_latency.py).
name: qp_tracking
description: "Torque limits: the Exp. #1 references on the rigid model under torque limits max(0.6 peak FND, 1.5 g(q0)); FND-QP vs identity QP vs clipped FND"
robot:
  urdf: ../upper17.urdf
  tasks: ../tasks.yaml
duration: 2.0
control_period: 0.001
substeps: 4
initial:
  q: q_d0
reference:
  q_d0: q0
  initial_error:
    T1: [0.03, -0.03, 0.03]
    T6: 0.15
  terms:
    - {task: T1, axis: 1, a: 0.075, omega: 6.2832}
    - {task: T1, axis: 2, a: 0.04, omega: 6.2832}
    - {task: T2, axis: 0, a: 0.10, omega: 3.1416}
    - {task: T2, axis: 2, a: -0.08, omega: 3.1416}
    - {task: T3, axis: 2, a: 0.04, omega: 3.1416}
    - {task: T4, axis: 1, a: 0.06, omega: 2.0944}
    - {task: T5, axis: 0, a: 0.04, omega: 2.0944}
    - {task: T6, a: -0.08, omega: 3.1416}
    - {task: T7, a: 0.08, omega: 2.0944}
controllers: [fnd_qp, identity_qp, fnd_clipped]
torque_limits:
  max: [11.52, 160.9, 82.93, 48.63, 35.62, 16.42, 27.28, 1.988, 4.09, 0.1, 41.34, 56.56, 15.48, 29.46, 2.146, 4.92, 0.1]   # Nm; min = -max
