# Continuous vertical turbulence for the whole episode: von Karman spectrum (3rd-order rational
# shaping filter), scale length 762 m (2500 ft, MIL-F-8785C above 2000 ft), sigma_w drawn per
# episode. The filter states are part of the plant (stationary at t = 0).
name: turbulence
description: von Karman turbulence, sigma_w 1-4 m/s, L_w = 762 m
duration: 0.5
dt: 1.0e-3
events:
  gust:
    count: [0, 0]
  turbulence:
    probability: 1.0
    spectrum: von_karman         # or dryden
    length_scale: 762.0          # [m]
    sigma: [1.0, 4.0]            # [m/s]
