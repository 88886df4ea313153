# Torque-limit benchmark scenario (docs/qp.md, "Latency"): a T1 step of 5 cm per axis on lwr7, under
# torque limits, for the closed-loop states that benchmarks/qp_latency.py replays through the embedded QP.
# Gains: tasks.yaml's T1; T2 and T3 softer than tasks.yaml because this model's wrist is light (M has
# eigenvalues down to 2.4e-4): with tasks.yaml's T2/T3 gains the sampled (1 kHz) FND loop diverges here.
# Torque limits, tau_max = -tau_min, by the rule of robots/planar6/scenarios/qp_step.yaml with a floor:
#   tau_max_j = max(0.6 peak_j, 1.5 max_t |g_j(q(t))|, 0.1 Nm) over the unconstrained FND run of this file
#   peak = (0.381, 50.06, 1.366, 41.23, 0.484, 0.402, 0.000) Nm
#   max |g| = (0, 40.75, 0.703, 14.59, 0.213, 0.214, 0) Nm
# (the floor keeps a joint that the run barely uses from being pinned at zero torque).
name: qp_step
description: "Torque limits: T1 step of 0.05 m per axis under torque limits max(0.6 peak FND, 1.5 g(goal)); FND-QP vs identity QP vs clipped FND"
robot:
  urdf: ../lwr7.urdf
  tasks: ../tasks.yaml
duration: 2.0
control_period: 0.001
substeps: 4
initial:
  q: q_d0
reference:
  q_d0: q0
  initial_error:
    T1: [-0.05, 0.05, -0.05]
controllers: [fnd_qp, identity_qp, fnd_clipped]
gains:
  T1: {K: 1000.0, D: 60.0}
  T2: {K: 2.0, D: 0.2}
  T3: {K: 5.0, D: 0.5}
torque_limits:
  max: [0.2286, 61.13, 1.054, 24.74, 0.3193, 0.3215, 0.1]   # Nm; min = -max
