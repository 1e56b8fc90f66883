# armtrack robot description: planar_3r
name: planar_3r
convention: standard
gravity: [0.0, -9.81, 0.0]
structure: planar
default_q: [0.3, 0.6, -0.4]
task_rows: [0, 1, 5]
links:
- a: 1.0
  alpha: 0.0
  d: 0.0
  theta: 0.0
  joint: revolute
  qlim: [-3.141592653589793, 3.141592653589793]
  vlim: 3.141592653589793
  alim: 12.566370614359172
  mass: 1.0
  com: [-0.5, 0.0, 0.0]
  inertia: [0.0, 0.08333333333333333, 0.08333333333333333]
- a: 1.0
  alpha: 0.0
  d: 0.0
  theta: 0.0
  joint: revolute
  qlim: [-3.141592653589793, 3.141592653589793]
  vlim: 3.141592653589793
  alim: 12.566370614359172
  mass: 1.0
  com: [-0.5, 0.0, 0.0]
  inertia: [0.0, 0.08333333333333333, 0.08333333333333333]
- a: 0.5
  alpha: 0.0
  d: 0.0
  theta: 0.0
  joint: revolute
  qlim: [-3.141592653589793, 3.141592653589793]
  vlim: 3.141592653589793
  alim: 12.566370614359172
  mass: 0.5
  com: [-0.25, 0.0, 0.0]
  inertia: [0.0, 0.010416666666666666, 0.010416666666666666]
