# Centre of mass and the tool's orientation relative to the forearm (euler_zyx).
name: cont6_com
q0: [0.0, 0.3, 0.8, 0.5, 0.9, 0.0]
tasks:
  - {name: com, type: com, K: 100.0, D: 20.0}
  - {name: wrist, type: relative_orientation, frame: tool, relative_to: link3, coordinates: euler_zyx,
     K: [30.0, 40.0, 50.0], D: 8.0}
