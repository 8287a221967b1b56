"""Physical defaults shared by the models: glass beads under standard gravity."""

#: Standard gravity, m/s^2.
STANDARD_GRAVITY = 9.81
#: Gravity used by the paper's validation (Table 1, eq. 21-22), m/s^2.
PAPER_GRAVITY = 9.8
#: Soda-lime glass, the usual grains of silo experiments, kg/m^3.
GLASS_DENSITY = 2500.0
#: Bulk density of a random pack of glass beads (packing fraction 0.6), kg/m^3.
GLASS_BULK_DENSITY = 1500.0
#: The smallest grain the models take, m: a micrometre. Finer powders hold together by
#: cohesion, which the models have none of; and far below it a grain's weight and a
#: column's base area underflow in double precision (to 0.0 at r = 1e-160 m, and a
#: base pressure of 0 / 0).
MIN_GRAIN_SIZE = 1e-6
