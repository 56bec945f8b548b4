# Stage fluid (issue 6): Eulerian fluid solver pushed by the reconstructed objects (paper §5).
# OpenVDB lives in src/core/fluid/vdb_bridge.cpp only.
fiv_find_openvdb()

fiv_add_core_library(fluid
  SOURCES src/core/fluid/fluid_params.cpp src/core/fluid/pressure.cpp src/core/fluid/multigrid.cpp src/core/fluid/fluid_solver.cpp
          src/core/fluid/fluid_liquid.cpp src/core/fluid/narrow_band.cpp src/core/fluid/mac_block.cpp src/core/fluid/splat_block.cpp
          src/core/fluid/fluid_smoke.cpp src/core/fluid/fluid_solids.cpp
          src/core/fluid/surface_shell.cpp src/core/fluid/vdb_bridge.cpp
          src/core/fluid/scene_anchors.cpp src/core/fluid/anchored_scene.cpp src/core/fluid/scene_placement.cpp
          src/core/fluid/emitter_authoring.cpp
  LIBS OpenVDB::openvdb TBB::tbb Eigen3::Eigen fiv_core_fluid_floor)
# The stage layer (fluid_stage.h): the solver with its policies over time.
target_sources(fiv_core_fluid PRIVATE src/core/fluid/fluid_stage.cpp src/core/fluid/live_pace.cpp)

# Floor plane -> gravity / fiv_world (PCL RANSAC); its own library so that PCL stays out of the solver.
find_package(PCL 1.13 REQUIRED COMPONENTS common sample_consensus)
fiv_add_core_library(fluid_floor
  SOURCES src/core/fluid/floor_plane.cpp src/core/fluid/world_frame.cpp
  LIBS ${PCL_COMMON_LIBRARIES} ${PCL_SAMPLE_CONSENSUS_LIBRARIES} Eigen3::Eigen)
target_include_directories(fiv_core_fluid_floor SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})

fiv_add_nodelet(fiv_fluid_nodelet CLASS fluid_in_video/Fluid NODE fluid_node
  SOURCES src/nodes/fluid_nodelet.cpp
  LIBS fiv_core_fluid)

fiv_add_nodelet(fiv_floor_plane_nodelet CLASS fluid_in_video/FloorPlane NODE floor_plane_node
  SOURCES src/nodes/floor_plane_nodelet.cpp
  LIBS fiv_core_fluid_floor)

fiv_add_tool(fiv_fluid_bench SOURCES src/tools/fluid_bench/fluid_bench.cpp LIBS fiv_core_fluid)

fiv_add_unit_test(test_fluid_pressure SOURCES test/core/fluid/test_pressure.cpp LIBS fiv_core_fluid)
fiv_add_unit_test(test_fluid_liquid SOURCES test/core/fluid/test_liquid.cpp LIBS fiv_core_fluid TBB::tbb)
fiv_add_unit_test(test_fluid_smoke SOURCES test/core/fluid/test_smoke.cpp LIBS fiv_core_fluid)
fiv_add_unit_test(test_fluid_mac_block SOURCES test/core/fluid/test_mac_block.cpp LIBS fiv_core_fluid TBB::tbb)
if(TARGET test_fluid_mac_block)
  target_include_directories(test_fluid_mac_block PRIVATE src/core/fluid)  # the solver's private block sampling
endif()
fiv_add_unit_test(test_fluid_floor SOURCES test/core/fluid/test_floor_plane.cpp LIBS fiv_core_fluid_floor)
fiv_add_unit_test(test_fluid_solids SOURCES test/core/fluid/test_solids.cpp LIBS fiv_core_fluid)
fiv_add_unit_test(test_fluid_world_frame SOURCES test/core/fluid/test_world_frame.cpp LIBS fiv_core_fluid_floor)
fiv_add_unit_test(test_fluid_live_pace SOURCES test/core/fluid/test_live_pace.cpp LIBS fiv_core_fluid)
fiv_add_unit_test(test_fluid_anchored_scene SOURCES test/core/fluid/test_anchored_scene.cpp
  test/core/fluid/test_fluid_stage_anchored.cpp LIBS fiv_core_fluid)

# The synthetic scene's exact meshes drive the solver for stills (needs stage synthetic).
if(FIV_ONLY_STAGES STREQUAL "" OR "synthetic" IN_LIST FIV_ONLY_STAGES)
  fiv_add_tool(fiv_fluid_synthetic SOURCES src/tools/fluid_bench/fluid_synthetic.cpp LIBS fiv_core_fluid fiv_core_synthetic)
  fiv_add_unit_test(test_fluid_floor_synthetic SOURCES test/core/fluid/test_floor_synthetic.cpp
    LIBS fiv_core_fluid_floor fiv_core_synthetic)
  # rostests of the two nodelets, driven by ground-truth meshes of the synthetic scenes ({two_objects,walker}_gt.bag,
  # made by the synthetic stage's fiv_synthetic_gt) and the fiv_world of bags/{two_objects,walker}.bag.
  if(CATKIN_ENABLE_TESTING)
    set(FIV_FLUID_GT_BAG ${CMAKE_BINARY_DIR}/bags/walker_gt.bag)
    set(FIV_FLUID_ROSTEST_DEPS fiv_synthetic_gt fiv_fluid_nodelet fiv_floor_plane_nodelet ${PROJECT_NAME}_generate_messages_py)
    if(TARGET tests)
      add_dependencies(tests ${FIV_FLUID_ROSTEST_DEPS})
    endif()
    fiv_add_integration_test(test/nodes/fluid_nodelet.test ARGS gt_bag:=${CMAKE_BINARY_DIR}/bags/two_objects_gt.bag
      DEPENDENCIES ${FIV_FLUID_ROSTEST_DEPS})
    fiv_add_integration_test(test/nodes/floor_plane_nodelet.test ARGS gt_bag:=${FIV_FLUID_GT_BAG}
      DEPENDENCIES ${FIV_FLUID_ROSTEST_DEPS})
  endif()
endif()

# The rendered liquid surface from the particles (particle_surface.h, anisotropic kernels; issue 18).
target_sources(fiv_core_fluid PRIVATE src/core/fluid/particle_surface.cpp src/core/fluid/free_jet.cpp)
fiv_add_unit_test(test_particle_surface SOURCES test/core/fluid/test_particle_surface.cpp LIBS fiv_core_fluid)
