"""Physical defaults shared by the models: glass beads under standard gravity."""

#: Standard gravity, m/s^2.
STANDARD_GRAVITY = 9.81
#: Gravity used by the paper's validation (Table 1, eq. 21-22), m/s^2.
PAPER_GRAVITY = 9.8
#: Soda-lime glass, the usual grains of silo experiments, kg/m^3.
GLASS_DENSITY = 2500.0
#: Bulk density of a random pack of glass beads (packing fraction 0.6), kg/m^3.
GLASS_BULK_DENSITY = 1500.0
