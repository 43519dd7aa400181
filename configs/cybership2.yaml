# CyberShip II, a 1:70 scale model of a supply vessel (L = 1.255 m), NTNU.
# Surge data from Skjetne, R., Smogeli, O.N. and Fossen, T.I. (2004), "A nonlinear
# ship manoeuvering model: identification and adaptive control with experiments for a
# model ship", Modeling, Identification and Control 25(1), 3-27:
# m = 23.8 kg, X_udot = -2.0 kg, X_u = -0.7225 kg/s, X_|u|u = -1.3274 kg/m,
# X_uuu = -5.8664 kg s/m^2, so R(u) = 0.7225 u + 1.3274 |u| u + 5.8664 u^3.
# The speed range includes going astern, a regime of its own.
name: CyberShip II (Skjetne et al. 2004)
source: Skjetne, Smogeli & Fossen (2004), MIC 25(1)
mass: 23.8             # [kg] rigid-body mass
added_mass: 2.0        # [kg] -X_udot
resistance:
  law: polynomial      # R = sum c_k |u|**(k-1) u
  coefficients: [0.7225, 1.3274, 5.8664]   # [N s/m], [N s^2/m^2], [N s^3/m^3]
speed_range: [-0.3, 1.0]   # [m/s]
tolerance: 0.01            # [m/s]
regimes:
  - name: astern
    membership: {shape: trapmf, params: [-0.3, -0.3, -0.1, 0.0]}
  - name: manoeuvring
    membership: {shape: trimf, params: [-0.1, 0.15, 0.5]}
    tune: {free: [1, 2], bounds: [[0.05, 0.3], [0.3, 0.7]]}
  - name: sea
    membership: {shape: trapmf, params: [0.15, 0.5, 1.0, 1.0]}
    tune: {free: [0, 1], bounds: [[0.05, 0.3], [0.3, 0.7]]}
