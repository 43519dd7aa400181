# The Holtrop & Mennen (1982) example ship: L 205 m, B 32 m, T 10 m, displacement
# 37500 m^3, lcb -0.75 % of L, A_BT 20 m^2 (h_B 4 m), C_M 0.98, C_WP 0.75, A_T 16 m^2,
# S_APP 50 m^2 (1+k2 1.5), C_stern 10. Holtrop, J. and Mennen, G.G.J. (1982), "An
# approximate power prediction method", International Shipbuilding Progress 29(335),
# 166-170, numerical example (p. 170).
# The resistance is fuzzyship.hull.HoltropMennen itself (revision 1984 by default;
# rho 1025 kg/m^3, nu 1.1883e-6 m^2/s, g 9.80665 m/s^2), so the rules' lines bound the
# formula, not a table of it (docs/holtrop.md). The hull particulars are SI whatever
# `units:` says. The mass defaults to rho * displacement = 1025 * 37500 = 38437500 kg.
name: Holtrop-Mennen (1982) example ship, 1984 revision
source: Holtrop & Mennen (1982), numerical example; fuzzyship.hull.HoltropMennen
added_mass: estimate   # Soding (1982): 2.7 rho V^(5/3) / L^2 = 2766720.9 kg (fuzzyship.hull.surge_added_mass)
resistance:
  law: holtrop
  length: 205.0                 # [m] L on the waterline
  beam: 32.0                    # [m] B
  draught_fore: 10.0            # [m] T_F
  draught_aft: 10.0             # [m] T_A
  displacement: 37500.0         # [m^3] moulded displacement volume
  lcb: -0.75                    # [% of L], forward of 0.5 L positive
  midship_coefficient: 0.98     # C_M [-]
  waterplane_coefficient: 0.75  # C_WP [-]
  bulb_area: 20.0               # [m^2] A_BT
  bulb_centre: 4.0              # [m] h_B above the keel
  transom_area: 16.0            # [m^2] A_T, immersed at rest
  appendage_area: 50.0          # [m^2] S_APP
  appendage_factor: 1.5         # 1+k2 [-]
  stern_coefficient: 10.0       # C_stern [-]: U-shaped sections with Hogner stern
speed_range: [0.0, 13.0]   # [m/s]; Fn <= 0.29, inside the method's Fn <= 0.45
tolerance: 0.1             # [m/s] largest speed band a rule may carry
regimes:
  - name: manoeuvring
    membership: {shape: trapmf, params: [0.0, 0.0, 4.0, 7.0]}
  - name: sea
    membership: {shape: trapmf, params: [4.0, 7.0, 13.0, 13.0]}
manoeuvres:   # thrust [N] = R(12.6 m/s) and R(8 m/s) of the formula
  - {name: accelerate to 12.6 m/s, thrust: [1713704.2], times: [0.0], u0: 0.0, duration: 3000.0}
  - {name: slow to 8 m/s, thrust: [561945.7], times: [0.0], u0: 12.6, duration: 3000.0}
