# armtrack robot description: puma560
name: puma560
convention: standard
gravity: [0.0, 0.0, -9.81]
structure: puma
default_q: [0.0, 0.7853981633974483, -3.141592653589793, 0.0, 0.7853981633974483, 0.0]
links:
- a: 0.0
  alpha: 1.5707963267948966
  d: 0.0
  theta: 0.0
  joint: revolute
  qlim: [-2.792526803190927, 2.792526803190927]
  vlim: 8.0
  alim: 20.0
  jlim: 200.0
  tau_lim: 97.6
  mass: 0.0
  com: [0.0, 0.0, 0.0]
  inertia: [0.35, 0.35, 0.35]
  motor_inertia: 0.0002
  gear_ratio: 62.6111
  radius: 0.1
- a: 0.4318
  alpha: 0.0
  d: 0.0
  theta: 0.0
  joint: revolute
  qlim: [-0.7853981633974483, 3.9269908169872414]
  vlim: 10.0
  alim: 20.0
  jlim: 200.0
  tau_lim: 186.4
  mass: 17.4
  com: [-0.3638, 0.006, 0.2275]
  inertia: [0.13, 0.524, 0.539]
  motor_inertia: 0.0002
  gear_ratio: 107.815
  radius: 0.08
- a: 0.0203
  alpha: -1.5707963267948966
  d: 0.15005
  theta: 0.0
  joint: revolute
  qlim: [-3.9269908169872414, 0.7853981633974483]
  vlim: 10.0
  alim: 20.0
  jlim: 200.0
  tau_lim: 89.4
  mass: 4.8
  com: [-0.0203, -0.0141, 0.07]
  inertia: [0.066, 0.086, 0.0125]
  motor_inertia: 0.0002
  gear_ratio: 53.7063
  radius: 0.06
- a: 0.0
  alpha: 1.5707963267948966
  d: 0.4318
  theta: 0.0
  joint: revolute
  qlim: [-1.9198621771937625, 2.9670597283903604]
  vlim: 5.0
  alim: 20.0
  jlim: 200.0
  tau_lim: 24.2
  mass: 0.82
  com: [0.0, 0.019, 0.0]
  inertia: [0.0018, 0.0013, 0.0018]
  motor_inertia: 3.3e-05
  gear_ratio: 76.0364
- a: 0.0
  alpha: -1.5707963267948966
  d: 0.0
  theta: 0.0
  joint: revolute
  qlim: [-1.7453292519943295, 1.7453292519943295]
  vlim: 5.0
  alim: 20.0
  jlim: 200.0
  tau_lim: 20.1
  mass: 0.34
  com: [0.0, 0.0, 0.0]
  inertia: [0.0003, 0.0004, 0.0003]
  motor_inertia: 3.3e-05
  gear_ratio: 71.923
  radius: 0.04
- a: 0.0
  alpha: 0.0
  d: 0.0
  theta: 0.0
  joint: revolute
  qlim: [-4.642575810304916, 4.642575810304916]
  vlim: 5.0
  alim: 20.0
  jlim: 200.0
  tau_lim: 21.3
  mass: 0.09
  com: [0.0, 0.0, 0.032]
  inertia: [0.00015, 0.00015, 4.0e-05]
  motor_inertia: 3.3e-05
  gear_ratio: 76.686
  radius: 0.03
