# Honey preset (fiv::fluid::honeyPreset): implicit viscosity, more PIC damping.
preset: honey
kind: liquid
flip_ratio: 0.5
viscosity: 0.05               # m^2/s: thick honey (real honey 2e-3..1e-2), visible at 4 cm cells
density: 1420.0
open_top: false
