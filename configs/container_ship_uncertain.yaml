# Son & Nomoto container ship (L = 175 m) as in configs/container_ship.yaml, with interval
# parameters: fuzzyship's bounds then enclose the speed of every ship in the family
# (docs/uncertainty.md). Everything above `uncertainty:` is a copy of container_ship.yaml.
# Son, K.H. and Nomoto, K. (1981), "On the coupled motion of steering and rolling of a
# high speed container ship", J.S.N.A. Japan 150; Fossen, T.I., Marine Systems
# Simulator (MSS), container.m.
name: Container ship (Son & Nomoto), uncertain
source: Son & Nomoto (1981); Fossen, MSS container.m
mass: 21753716.0       # [kg] rigid-body mass
added_mass: 653697.0   # [kg] surge added mass
resistance:
  law: power           # R = coefficient*|u|**(exponent-1)*u
  coefficient: 6632.8  # [N s^2/m^2] = 0.5 rho L^2 |X'uu|
  exponent: 2.0
speed_range: [0.0, 17.0]   # [m/s]
tolerance: 0.05            # [m/s] largest speed band a rule may carry
regimes:
  - name: manoeuvring
    membership: {shape: trapmf, params: [0.0, 0.0, 5.0, 8.0]}
    tune: {free: [2, 3], bounds: [[3.0, 6.5], [6.5, 10.0]]}
  - name: sea
    membership: {shape: trapmf, params: [5.0, 8.0, 17.0, 17.0]}
    tune: {free: [0, 1], bounds: [[3.0, 6.5], [6.5, 10.0]]}
propeller:
  diameter: 6.533          # [m]
  kt: [0.527, -0.455]      # K_T(J) = 0.527 - 0.455 J
  wake_fraction: 0.184
  thrust_deduction: 0.175
  water_density: 1025.0    # [kg/m^3]
  max_rpm: 160.0           # [rev/min]
# The intervals are ILLUSTRATIVE, chosen for a robustness example; none is a measured
# scatter of this ship.
uncertainty:
  # +-15 % on the MSS resistance coefficient 6632.8 N s^2/m^2 (fouling, draught, weather)
  resistance_factor: [0.85, 1.15]
  # +-5 % of the total mass 21753716 + 653697 = 22407413 kg (rigid body + surge added
  # mass above): loading condition and added-mass estimate
  mass: [21287042.35, 23527783.65]   # [kg], added mass included
  # a head current of up to 0.5 m/s; none from astern, because this model has no
  # astern range: with u_c > 0 the speed through the water u - u_c < 0 near rest
  current: [-0.5, 0.0]               # [m/s]
  # around the MSS propeller's w = 0.184 (-18 %/+20 %) and t = 0.175 (+-14 %)
  wake_fraction: [0.15, 0.22]
  thrust_deduction: [0.15, 0.20]
  # disturbance_force: [-5.0e+4, 5.0e+4]   # [N] wind and waves; not used in this example
manoeuvres:
  - {name: accelerate to 120 rpm, rpm: [120.0], times: [0.0], u0: 0.0, duration: 1500.0}
  # 140 rpm, not 160 as in container_ship.yaml: at 160 rpm the lightest, least resisted
  # ship of the family would pass 17 m/s, the top of speed_range, and the bound with it
  - {name: 70 to 140 rpm, rpm: [70.0, 70.0, 140.0], times: [0.0, 100.0, 160.0], u0: 7.3, duration: 1500.0}
  - {name: stop engine, rpm: [0.0], times: [0.0], u0: 12.5, duration: 1500.0}
