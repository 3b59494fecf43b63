# One to three sharp-edged gusts (Eq. 16) per episode at the wing's flight Mach number.
# Units: SI (times in s, velocities in m/s); see docs/env.md and wing_env/envs/scenario.py.
name: gust
description: one to three sharp-edged gusts, random sign, persistent or finite
duration: 0.5            # episode length [s]
dt: 1.0e-3               # control interval [s]
mach: null               # null: the wing's flight.mach_normal (default 2.5)
actuator:
  model: moment          # moment: flap twist moment only; flap: moment + flap lift
  flap_chord_fraction: 0.2
  max_deflection_deg: 10.0
  time_constant: null    # first-order lag [s]
  rate_limit_deg_s: null # flap rate limit [deg/s]
events:
  gust:
    count: [1, 3]
    velocity: [5.0, 25.0]        # |V_G| [m/s]
    random_sign: true
    onset: [0.0, 0.25]           # [s]
    persistent_probability: 0.5
    length: [0.02, 0.2]          # finite gusts [s]
  boom:
    count: [0, 0]
  turbulence:
    probability: 0.0
reward:
  q_w: 1.0
  q_phi: 1.0
  r_u: 0.1
  reference_gust: 15.0           # V_ref [m/s] of the reference (w_ref, phi_ref)
failure:
  tip_deflection: null           # [m]; null: half the semispan
  penalty: true
observation:
  noise_std: 0.0
  events: false
  mach: false
  bound: 100.0
