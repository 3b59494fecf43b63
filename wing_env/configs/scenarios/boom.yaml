# One or two sonic-boom / blast N-waves (Eq. 18) per episode. P_m hat and tau_p are the paper's
# nondimensional parameters (P_m = 2 b1 U_n^2 P_m_hat / b [N/m], tau_p in tau = U_n t / b).
name: boom
description: one or two N-waves, r from 1 (blast) to 2 (sonic boom)
duration: 0.5
dt: 1.0e-3
events:
  gust:
    count: [0, 0]
  boom:
    count: [1, 2]
    pressure_hat: [2.0e-4, 1.0e-3]
    tau_p: [10.0, 50.0]          # [tau]
    r: [1.0, 2.0]
    random_sign: false
    onset: [0.0, 0.25]           # [s]
