# The worked example of Mielewczyk (2013), "Linearization of the ship equations of
# motion", Journal of KONES Powertrain and Transport 20(2), 269-275, eqs. (2.1)-(2.2):
# dy/dt + y**2 = t**2 + 1 on 1 <= y <= 4, a unit mass with R = y**2.
# One regime spanning the whole range; tolerance 0.45 m/s is the band (b - B)/a of the
# single interval [1, 4] (eq. 1.17, Table 2.1), so the model has exactly one rule.
name: Mielewczyk (2013) example 1
source: Mielewczyk (2013), eqs. (2.1)-(2.4)
mass: 1.0              # [kg] unit mass of eq. (1.1)
resistance:
  law: power
  coefficient: 1.0     # R = y**2
  exponent: 2.0
speed_range: [1.0, 4.0]    # [m/s], eq. (2.2)
tolerance: 0.45            # [m/s]
regimes:
  - name: whole range
    membership: {shape: trapmf, params: [1.0, 1.0, 4.0, 4.0]}
