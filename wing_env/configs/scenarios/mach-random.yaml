# Normal Mach number drawn per episode from the grid 1.6, 1.7, ..., 3.0 (plants precomputed and
# cached). The default wing diverges above M_n = 2.88, so the last grid points are open-loop
# unstable. The Mach number is observed (scaled to [-1, 1]).
name: mach-random
description: sharp-edged gusts at a random normal Mach number in 1.6-3.0
duration: 0.5
dt: 1.0e-3
mach:
  low: 1.6
  high: 3.0
  step: 0.1
events:
  gust:
    count: [1, 2]
    velocity: [5.0, 20.0]
observation:
  mach: true
