# armtrack robot description: cartesian_ppp
name: cartesian_ppp
convention: standard
gravity: [0.0, 0.0, -9.81]
structure: cartesian
default_q: [0.5, 0.5, 0.5]
task_rows: [0, 1, 2]
links:
- a: 0.0
  alpha: -1.5707963267948966
  d: 0.0
  theta: 0.0
  joint: prismatic
  qlim: [0.0, 1.0]
  vlim: 1.0
  alim: 5.0
  tau_lim: 500.0
  mass: 10.0
  com: [0.0, 0.0, 0.0]
  inertia: [0.0, 0.0, 0.0]
- a: 0.0
  alpha: 1.5707963267948966
  d: 0.0
  theta: 1.5707963267948966
  joint: prismatic
  qlim: [0.0, 1.0]
  vlim: 1.0
  alim: 5.0
  tau_lim: 500.0
  mass: 6.0
  com: [0.0, 0.0, 0.0]
  inertia: [0.0, 0.0, 0.0]
- a: 0.0
  alpha: 0.0
  d: 0.0
  theta: -1.5707963267948966
  joint: prismatic
  qlim: [0.0, 1.0]
  vlim: 1.0
  alim: 5.0
  tau_lim: 500.0
  mass: 3.0
  com: [0.0, 0.0, 0.0]
  inertia: [0.0, 0.0, 0.0]
