# Small actuator authority: a 2.5 deg flap (a quarter of the default moment) with a realistic
# servo (5 ms lag, 100 deg/s rate limit) against strong gusts, so the action saturates.
name: saturated
description: strong gusts against a +-2.5 deg flap with lag and rate limit
duration: 0.5
dt: 1.0e-3
actuator:
  model: moment
  flap_chord_fraction: 0.2
  max_deflection_deg: 2.5
  time_constant: 0.005           # [s]
  rate_limit_deg_s: 100.0        # [deg/s]
events:
  gust:
    count: [1, 2]
    velocity: [15.0, 25.0]
    onset: [0.0, 0.25]
    persistent_probability: 0.5
