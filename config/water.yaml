# Water preset (fiv::fluid::waterPreset): nearly inviscid FLIP liquid.
preset: water
kind: liquid
flip_ratio: 0.95
viscosity: 0.0                # real water (1e-6 m^2/s) is far below the grid's numerical viscosity
density: 1000.0
open_top: false
