# Active flutter suppression: the flutter test wing (configs/wings/flutter.yaml) flown at
# M_n = 3.6, above its flutter boundary and far below its divergence Mach number, so the open
# loop is dynamically unstable and a controller must stabilise it (docs/env.md, "Flutter
# scenario"). Light gusts excite the flutter mode; the nominal +-10 deg flap, no servo limits.
name: flutter
description: flutter test wing above its flutter boundary (open loop unstable), light gusts
duration: 0.5
dt: 1.0e-3
wing: flutter                  # configs/wings/flutter.yaml (flight.mach_normal 3.6)
wing_overrides: []
mach: null                     # the wing's flight.mach_normal
actuator:
  model: moment
  flap_chord_fraction: 0.2
  max_deflection_deg: 10.0
events:
  gust:
    count: [1, 2]
    velocity: [2.0, 8.0]       # |V_G| [m/s]
    random_sign: true
    onset: [0.0, 0.25]         # [s]
    persistent_probability: 0.5
    length: [0.02, 0.2]        # [s]
