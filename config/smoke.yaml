# Smoke preset (fiv::fluid::smokePreset): density + temperature, buoyancy, vorticity confinement.
preset: smoke
kind: smoke
open_top: true
density: 1.2
buoyancy_density: 0.05
buoyancy_temperature: 0.6
vorticity: 0.15
temperature_dissipation: 0.5
maccormack: true
