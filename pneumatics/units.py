"""Unit conversions at the edges: the seed works in inches, psi, pounds and mph; everything inside is SI.

Multiply a seed value by the constant to get SI (e.g. ``11 * IN`` -> metres, ``70 * PSI`` -> pascal gauge).
"""
IN = 0.0254            # m per inch
MM = 1e-3              # m per millimetre
MM2 = MM * MM          # m^2 per square millimetre
G = 1e-3               # kg per gram (g/s flows in figures)
IN2 = IN * IN          # m^2 per square inch
IN3 = IN2 * IN         # m^3 per cubic inch
FT = 0.3048            # m per foot
PSI = 6894.757293168   # Pa per psi
LB = 0.45359237        # kg per pound (mass)
LBF = 4.4482216152605  # N per pound-force
MPH = 0.44704          # m/s per mph
GALLON = 3.785411784e-3  # m^3 per US gallon
G0 = 9.80665           # standard gravity, m/s^2
