# The nominal +-10 deg flap behind a realistic servo: first-order lag 8 ms, rate limit
# 60 deg/s, and noisy sensors. LQR/LQG ignore the rate limit (and the lag's effect on what can
# be commanded), so constraint-aware controllers (MPC, RL) have room to do better.
name: servo
description: gusts against the +-10 deg flap with an 8 ms, 60 deg/s servo and sensor noise
duration: 0.5
dt: 1.0e-3
actuator:
  model: moment
  flap_chord_fraction: 0.2
  max_deflection_deg: 10.0
  time_constant: 0.008           # [s] first-order servo lag
  rate_limit_deg_s: 60.0         # [deg/s]
events:
  gust:
    count: [1, 2]
    velocity: [5.0, 15.0]        # |V_G| [m/s]
    random_sign: true
    onset: [0.0, 0.25]           # [s]
    persistent_probability: 0.5
    length: [0.02, 0.2]          # [s]
observation:
  noise_std: 0.05                # sensor noise [scaled units]
