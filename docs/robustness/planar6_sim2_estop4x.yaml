# Sim #2 (robots/planar6/scenarios/sim2_regulation.yaml) with the emergency stop at 4x the URDF velocity
# limits (and at the URDF efforts): the URDF's 2-5 rad/s are exceeded by the step response itself at
# gain scales >= 2, so this variant separates instability from fast but stable motion in the map.
name: sim2_regulation_estop4x
description: "Sim #2 with the e-stop at 4x the URDF velocity limits"
robot:
  urdf: ../../robots/planar6/planar6.urdf
  tasks: ../../robots/planar6/tasks.yaml
duration: 4.0
control_period: 0.001
substeps: 4
initial:
  q: q_d0
reference:
  q_d0: q0
  initial_error:
    T1: [-0.17, -0.24]
    T2: 34 deg
    T3: -12 deg
    T4: -0.28
    T5: -25 deg
gains:
  T1: {K: 150.0, D: 30.0}
  T2: {K: 40.0, D: 4.0}
  T3: {K: 80.0, D: 8.0}
  T4: {K: 100.0, D: 10.0}
  T5: {K: 25.0, D: 2.5}
emergency_stop: {velocity_scale: 4.0}
