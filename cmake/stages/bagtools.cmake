# Stage "bagtools": bag makers, the lockstep player, the video writer nodelet, the pipeline
# launch skeleton and its integration test. See docs/bagtools.md.

# ROS-free core: frame sources, calibration files, video file writer.
fiv_add_core_library(bagtools SOURCES
  src/core/video/frame_source.cpp
  src/core/video/calibration.cpp
  src/core/video/video_file_writer.cpp
  src/core/video/uncalibrated_rectify.cpp
  LIBS opencv_features2d)

# Bag writing (rosbag, no master): shared by both makers and the unit tests.
add_library(fiv_bagmaker SHARED src/tools/bag_maker/bag_maker.cpp)
target_include_directories(fiv_bagmaker PUBLIC ${PROJECT_SOURCE_DIR}/src/tools/bag_maker)
target_link_libraries(fiv_bagmaker PUBLIC fiv_core_bagtools fiv_ros ${catkin_LIBRARIES})
add_dependencies(fiv_bagmaker ${PROJECT_NAME}_generate_messages_cpp)
install(TARGETS fiv_bagmaker LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

fiv_add_tool(fiv_make_bag SOURCES src/tools/bag_maker/make_bag_main.cpp LIBS fiv_bagmaker)
fiv_add_tool(fiv_make_multicam_bag SOURCES src/tools/bag_maker/make_multicam_bag_main.cpp LIBS fiv_bagmaker)

add_library(fiv_player_utils SHARED src/tools/player/player_utils.cpp)
target_include_directories(fiv_player_utils PUBLIC ${PROJECT_SOURCE_DIR}/src/tools/player)
target_link_libraries(fiv_player_utils PUBLIC ${catkin_LIBRARIES} ${OpenCV_LIBS})
target_include_directories(fiv_player_utils PUBLIC ${catkin_INCLUDE_DIRS})
install(TARGETS fiv_player_utils LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
fiv_add_tool(fiv_lockstep_player SOURCES src/tools/player/lockstep_player.cpp LIBS fiv_player_utils)

fiv_add_nodelet(fiv_video_writer_nodelet CLASS fluid_in_video/VideoWriter
  SOURCES src/nodes/video_writer_nodelet.cpp LIBS fiv_core_bagtools
  NODE video_writer_node NODE_ALIAS fiv_video_writer)

if(CATKIN_ENABLE_TESTING)
  # Small bags for the integration tests, made with fiv_make_bag from generated PNG folders.
  set(FIV_BAGTOOLS_TEST_DATA ${CMAKE_BINARY_DIR}/test_data)
  add_custom_command(
    OUTPUT ${FIV_BAGTOOLS_TEST_DATA}/bagtools_small.bag ${FIV_BAGTOOLS_TEST_DATA}/bagtools_small_png.bag
    COMMAND ${CMAKE_COMMAND} -E make_directory ${FIV_BAGTOOLS_TEST_DATA}
    COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/pipeline/make_test_bag.py $<TARGET_FILE:fiv_make_bag>
            ${FIV_BAGTOOLS_TEST_DATA}/bagtools_small.bag 8 2 none
    COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/pipeline/make_test_bag.py $<TARGET_FILE:fiv_make_bag>
            ${FIV_BAGTOOLS_TEST_DATA}/bagtools_small_png.bag 8 2 png
    DEPENDS fiv_make_bag ${PROJECT_SOURCE_DIR}/test/pipeline/make_test_bag.py
    COMMENT "bagtools: integration test bags")
  add_custom_target(bagtools_test_bags
    DEPENDS ${FIV_BAGTOOLS_TEST_DATA}/bagtools_small.bag ${FIV_BAGTOOLS_TEST_DATA}/bagtools_small_png.bag)
  if(TARGET tests)
    add_dependencies(tests bagtools_test_bags fiv_lockstep_player fiv_video_writer_nodelet)
  endif()
  set(FIV_BAGTOOLS_IT_DEPS bagtools_test_bags fiv_lockstep_player fiv_video_writer_nodelet)
  fiv_add_integration_test(test/pipeline/bagtools_pipeline.test
    ARGS bag:=${FIV_BAGTOOLS_TEST_DATA}/bagtools_small.bag DEPENDENCIES ${FIV_BAGTOOLS_IT_DEPS})
  fiv_add_integration_test(test/pipeline/bagtools_pipeline_compressed.test
    ARGS bag:=${FIV_BAGTOOLS_TEST_DATA}/bagtools_small_png.bag DEPENDENCIES ${FIV_BAGTOOLS_IT_DEPS})
  fiv_add_integration_test(test/nodes/lockstep_player.test
    ARGS bag:=${FIV_BAGTOOLS_TEST_DATA}/bagtools_small.bag DEPENDENCIES ${FIV_BAGTOOLS_IT_DEPS})
  fiv_add_integration_test(test/nodes/lockstep_player_window.test
    ARGS bag:=${FIV_BAGTOOLS_TEST_DATA}/bagtools_small.bag DEPENDENCIES ${FIV_BAGTOOLS_IT_DEPS})
  fiv_add_integration_test(test/pipeline/bagtools_pipeline_live.test
    ARGS bag:=${FIV_BAGTOOLS_TEST_DATA}/bagtools_small.bag DEPENDENCIES ${FIV_BAGTOOLS_IT_DEPS})
endif()

fiv_add_unit_test(test_bagtools SOURCES
  test/core/bagtools/test_calibration.cpp
  test/core/bagtools/test_video_io.cpp
  test/core/bagtools/test_bag_maker.cpp
  test/core/bagtools/test_player_utils.cpp
  LIBS fiv_bagmaker fiv_core_bagtools fiv_player_utils)

# fiv_make_bag --uncalibrated on a synthetic pair with a known calibration (needs stage synthetic).
if(FIV_ONLY_STAGES STREQUAL "" OR "synthetic" IN_LIST FIV_ONLY_STAGES)
  fiv_add_unit_test(test_uncalibrated SOURCES test/core/bagtools/test_uncalibrated.cpp
    LIBS fiv_core_bagtools fiv_core_synthetic)
endif()

if(CATKIN_ENABLE_TESTING)
  # The checker publishes fluid_in_video/Mesh from Python: needs the generated Python messages.
  fiv_add_integration_test(test/nodes/read_mesh_from_bag.test
    DEPENDENCIES ${PROJECT_NAME}_generate_messages_py)
  if(TARGET tests)
    add_dependencies(tests ${PROJECT_NAME}_generate_messages_py)
  endif()
endif()

# Mesh topics -> MarkerArray for rviz (/fiv/markers/<name>).
fiv_add_nodelet(fiv_mesh_markers_nodelet CLASS fluid_in_video/MeshMarkers
  SOURCES src/nodes/mesh_markers_nodelet.cpp NODE mesh_markers_node NODE_ALIAS fiv_mesh_markers)
