# Fluid nodelet (fluid_in_video/Fluid) parameters: the defaults of the C++ code
# (fiv::fluid::FluidParams, water preset). Loaded first by launch/fluid.launch, then the
# preset (water|honey|smoke.yaml), then the scene (config/scene_*.yaml: domain, volumes,
# emitters, drains). Units: metres, seconds, kelvin, kg/m^3.
preset: water                 # water | honey | smoke: starting values of everything below
kind: liquid                  # liquid | smoke
world_frame: fiv_world        # gravity-aligned frame (z up) of the grid; tf from the input's frame
surface_frame: ""             # frame of /fiv/fluid/surface; "" = the object mesh's (stereo_left_optical)
output_dir: ""                # when set: fluid_NNNNNN.vdb (+ .ply for liquids) per frame there
tf_timeout: 0.5               # s to wait for fiv_world <- mesh frame
queue_size: 30                # object meshes buffered (offline: every one is simulated; pipeline.launch live:=true sets 1)
max_frame_sim_time: 0.0       # s simulated per object mesh at most, 0 = the whole stamp gap (pipeline.launch live:=true sets 1.0)
live_pace_target: 0.0         # live: wall s of stepping per simulated s at most, else a coarser grid (0 = off; live:=true sets 0.5)
live_max_cell_scale: 3        # live: the coarsest cells, this many times the placed voxel (the simulation restarts at each change)
live_pace_window: 1.0         # live: s simulated per pace measurement
reset_on_time_jump: true      # stamps jumping back > 1 s (bag loop) restart the simulation
emitters_enabled: true        # all emitters on / off (live: config/Fluid.cfg)
background_thickness: 0.3     # m: an open 2.5-D /fiv/background/mesh is extruded this far from the camera
domain_min: [-1.0, -1.0, 0.0] # m, fiv_world box of the MAC grid
domain_max: [1.0, 1.0, 2.0]   # m
voxel_size: 0.04              # m, cubic cells
gravity: [0.0, 0.0, -9.81]    # m/s^2 in fiv_world
open_top: false               # +z face open (p = 0, fluid leaving is deleted)
density: 1000.0               # kg/m^3 (reported pressure scale only: one-way coupling)
cfl: 1.0                      # max cells per sub-step, on fluid and solid speeds
max_substeps: 40              # per input frame; the last takes the rest of the frame
min_substep: 0.0001           # s
pressure_tolerance: 1.0e-7    # relative residual of the pressure PCG
pressure_max_iterations: 2000
pressure_solver: mgpcg         # mgpcg (multigrid-preconditioned CG, McAdams et al. 2010) | icpcg (incomplete Cholesky, baseline)
flip_ratio: 0.95              # FLIP/PIC blend (1 = FLIP)
viscosity: 0.0                # m^2/s kinematic; > 0: implicit viscosity solve
particles_per_axis: 2         # 2^3 particles per cell when seeding volumes
seed_jitter: 0.0              # of the particle spacing (0: lattice)
density_correction: 1.0       # implicit density projection of the particles (0 = off)
density_wall_release: true    # the density projection may move particles off the domain walls
volume_matched_surface: true  # the liquid surface (simulation and outputs) iso-shifted to the particles' volume
max_surface_shift: 0.25       # cells, cap of that shift
narrow_band_cells: 0          # narrow-band FLIP: particles within N cells of the surface, the interior on the grid (0 = off; else 2-16)
buoyancy_density: 0.05        # smoke: m/s^2 down per unit density
buoyancy_temperature: 0.6     # smoke: m/s^2 up per kelvin above ambient
ambient_temperature: 0.0      # K
vorticity: 0.15               # smoke: vorticity confinement epsilon
density_dissipation: 0.0      # smoke: 1/s
temperature_dissipation: 0.5  # smoke: 1/s
maccormack: true              # smoke: MacCormack advection of density/temperature
seed: 1                       # RNG seed of emitters and jitter
