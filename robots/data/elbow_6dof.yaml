# armtrack robot description: elbow_6dof
name: elbow_6dof
convention: standard
gravity: [0.0, 0.0, -9.81]
structure: elbow_spherical_wrist
default_q: [0.0, 0.6, -1.2, 0.0, 0.8, 0.0]
links:
- a: 0.0
  alpha: 1.5707963267948966
  d: 0.0
  theta: 0.0
  joint: revolute
  qlim: [-3.141592653589793, 3.141592653589793]
  vlim: 2.0
  alim: 10.0
  jlim: 200.0
  tau_lim: 200.0
  mass: 4.0
  com: [0.0, 0.0, -0.02]
  inertia: [0.012, 0.012, 0.012]
  motor_inertia: 0.0001
  gear_ratio: 50.0
  radius: 0.06
- a: 0.5
  alpha: 0.0
  d: 0.0
  theta: 0.0
  joint: revolute
  qlim: [-3.141592653589793, 3.141592653589793]
  vlim: 2.0
  alim: 10.0
  jlim: 200.0
  tau_lim: 200.0
  mass: 3.0
  com: [-0.25, 0.0, 0.0]
  inertia: [0.0024000000000000002, 0.0637, 0.0637]
  motor_inertia: 0.0001
  gear_ratio: 50.0
  radius: 0.04
- a: 0.5
  alpha: 0.0
  d: 0.0
  theta: 0.0
  joint: revolute
  qlim: [-3.141592653589793, 3.141592653589793]
  vlim: 2.0
  alim: 10.0
  jlim: 200.0
  tau_lim: 100.0
  mass: 2.5
  com: [-0.25, 0.0, 0.0]
  inertia: [0.002, 0.05308333333333334, 0.05308333333333334]
  motor_inertia: 0.0001
  gear_ratio: 50.0
  radius: 0.04
- a: 0.0
  alpha: -1.5707963267948966
  d: 0.0
  theta: 0.0
  joint: revolute
  qlim: [-3.141592653589793, 3.141592653589793]
  vlim: 2.0
  alim: 10.0
  jlim: 200.0
  tau_lim: 20.0
  mass: 0.8
  com: [0.0, 0.0, -0.02]
  inertia: [0.0024000000000000002, 0.0024000000000000002, 0.0024000000000000002]
  motor_inertia: 0.0001
  gear_ratio: 30.0
  radius: 0.035
- a: 0.0
  alpha: 1.5707963267948966
  d: 0.0
  theta: 0.0
  joint: revolute
  qlim: [-3.141592653589793, 3.141592653589793]
  vlim: 2.0
  alim: 10.0
  jlim: 200.0
  tau_lim: 20.0
  mass: 0.6
  com: [0.0, 0.0, -0.02]
  inertia: [0.0018, 0.0018, 0.0018]
  motor_inertia: 0.0001
  gear_ratio: 30.0
  radius: 0.035
- a: 0.0
  alpha: 0.0
  d: 0.1
  theta: 0.0
  joint: revolute
  qlim: [-3.141592653589793, 3.141592653589793]
  vlim: 2.0
  alim: 10.0
  jlim: 200.0
  tau_lim: 10.0
  mass: 0.3
  com: [0.0, 0.0, -0.05]
  inertia: [0.0009, 0.0009, 0.0009]
  motor_inertia: 0.0001
  gear_ratio: 30.0
  radius: 0.03
