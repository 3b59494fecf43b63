# Several events per episode: gusts, N-waves and (half of the episodes) Dryden turbulence.
name: mixed
description: up to two gusts and two N-waves, turbulence in half of the episodes
duration: 0.5
dt: 1.0e-3
events:
  gust:
    count: [0, 2]
    velocity: [5.0, 20.0]
    onset: [0.0, 0.4]
  boom:
    count: [0, 2]
    pressure_hat: [2.0e-4, 8.0e-4]
    tau_p: [10.0, 50.0]
    r: [1.0, 2.0]
    random_sign: true
    onset: [0.0, 0.4]
  turbulence:
    probability: 0.5
    spectrum: dryden
    length_scale: 762.0
    sigma: [0.5, 3.0]
