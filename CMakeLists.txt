cmake_minimum_required(VERSION 3.16)
# C as well as CXX: PCL drags VTK, whose MPI targets need the C language enabled.
project(fluid_in_video C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
add_compile_options(-Wall -Wextra)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
  set(CMAKE_C_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

# Debian's ROS needs the system python, whatever comes first in PATH.
if(NOT PYTHON_EXECUTABLE)
  set(PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "" FORCE)
endif()
set(Python3_EXECUTABLE ${PYTHON_EXECUTABLE} CACHE FILEPATH "")

# What the code includes (scripts/check_package_xml.py compares these with package.xml).
set(FIV_CATKIN_COMPONENTS
  roscpp rosbag nodelet pluginlib std_msgs geometry_msgs sensor_msgs stereo_msgs visualization_msgs
  diagnostic_msgs diagnostic_updater tf2 tf2_ros tf2_eigen tf2_msgs rosgraph_msgs xmlrpcpp cv_bridge image_geometry
  message_filters dynamic_reconfigure topic_tools message_generation)
find_package(catkin REQUIRED COMPONENTS ${FIV_CATKIN_COMPONENTS})
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs highgui calib3d video videoio optflow ximgproc bgsegm)

add_message_files(FILES Mesh.msg VoxelGrid.msg StageStats.msg)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)

# dynamic_reconfigure: every config/*.cfg (stages add theirs there).
file(GLOB FIV_CFG_FILES ${PROJECT_SOURCE_DIR}/config/*.cfg)
if(FIV_CFG_FILES)
  generate_dynamic_reconfigure_options(${FIV_CFG_FILES})
endif()

# Exported to packages that find_package(catkin COMPONENTS fluid_in_video): the common and ROS
# glue libraries and the ROS-free core library of every configured stage (fiv_core_<stage>).
set(FIV_EXPORTED_LIBRARIES fiv_core_common fiv_ros)
foreach(stage segmentation stereo flow completion fluid render synthetic bagtools export)
  if(EXISTS ${PROJECT_SOURCE_DIR}/cmake/stages/${stage}.cmake AND
     ("${FIV_ONLY_STAGES}" STREQUAL "" OR stage IN_LIST FIV_ONLY_STAGES))
    list(APPEND FIV_EXPORTED_LIBRARIES fiv_core_${stage})
  endif()
endforeach()
catkin_package(
  INCLUDE_DIRS include
  LIBRARIES ${FIV_EXPORTED_LIBRARIES}
  CATKIN_DEPENDS message_runtime roscpp sensor_msgs stereo_msgs std_msgs geometry_msgs visualization_msgs
                 image_geometry
  DEPENDS OpenCV EIGEN3)

# ---------------------------------------------------------------------------------------------
# Core library: ROS-free. fiv_core is the umbrella target; each stage is its own library
# fiv_core_<stage>, so that a stage's heavy dependencies (OpenVDB, CGAL, EGL) stay with it.
add_library(fiv_core_common SHARED
  src/core/common/mesh.cpp
  src/core/common/ply_io.cpp
  src/core/common/voxel_grid.cpp
  src/core/common/stereo_camera.cpp
  src/core/common/primitives.cpp
  src/core/common/param_list.cpp
  src/core/common/stage.cpp)
target_include_directories(fiv_core_common PUBLIC ${PROJECT_SOURCE_DIR}/include ${OpenCV_INCLUDE_DIRS})
target_link_libraries(fiv_core_common PUBLIC Eigen3::Eigen ${OpenCV_LIBS})
# Input signatures of saved backgrounds (issue 15).
target_sources(fiv_core_common PRIVATE src/core/common/input_signature.cpp)

add_library(fiv_core INTERFACE)
target_link_libraries(fiv_core INTERFACE fiv_core_common)

# ROS glue shared by nodelets and tools: message conversions, parameter loading, markers.
add_library(fiv_ros SHARED
  src/fiv_ros/conversions.cpp
  src/fiv_ros/camera_conversions.cpp
  src/fiv_ros/stage_reporter.cpp
  src/fiv_ros/xmlrpc_params.cpp
  src/fiv_ros/ros_params.cpp
  src/fiv_ros/node_options.cpp
  src/fiv_ros/stage_log.cpp
  src/fiv_ros/image_conversions.cpp
  src/fiv_ros/stereo_messages.cpp
  src/fiv_ros/camera_info_cache.cpp
  src/fiv_ros/stage_front_end.cpp
  src/fiv_ros/newest_frame.cpp
  src/fiv_ros/stage_diagnostics.cpp
  src/fiv_ros/tf_lookup.cpp
  src/fiv_ros/emitter_messages.cpp)
target_include_directories(fiv_ros PUBLIC ${PROJECT_SOURCE_DIR}/src ${catkin_INCLUDE_DIRS})
target_link_libraries(fiv_ros PUBLIC fiv_core_common ${catkin_LIBRARIES})
add_dependencies(fiv_ros ${PROJECT_NAME}_generate_messages_cpp)
# Its headers are exported as <fiv_ros/*.h>, as the package includes them: installed there,
# linked there in devel.
file(GLOB FIV_ROS_HEADERS ${PROJECT_SOURCE_DIR}/src/fiv_ros/*.h)
file(MAKE_DIRECTORY ${CATKIN_DEVEL_PREFIX}/include/fiv_ros)
foreach(h ${FIV_ROS_HEADERS})
  get_filename_component(n ${h} NAME)
  file(CREATE_LINK ${h} ${CATKIN_DEVEL_PREFIX}/include/fiv_ros/${n} SYMBOLIC)
endforeach()
if(TARGET ${PROJECT_NAME}_gencfg)
  add_dependencies(fiv_ros ${PROJECT_NAME}_gencfg)
endif()

# One command-line parser for every tool (--help, unknown flags exit 2): linked by fiv_add_tool.
find_package(Boost REQUIRED COMPONENTS program_options)
add_library(fiv_cli STATIC src/tools/common/cli.cpp)
target_include_directories(fiv_cli PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(fiv_cli PUBLIC Boost::program_options)

# Every gtest target gets this main (catkin_add_gtest links gtest, not gtest_main).
set(FIV_GTEST_MAIN ${PROJECT_SOURCE_DIR}/test/core/gtest_main.cpp)
set(FIV_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Real data with ground truth")
if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  find_package(GTest REQUIRED)
  catkin_add_gtest(test_common ${FIV_GTEST_MAIN} test/core/common/test_mesh.cpp test/core/common/test_ply_io.cpp
                   test/core/common/test_stereo_camera.cpp test/core/common/test_newest_slot.cpp)
  target_link_libraries(test_common fiv_core_common)
  catkin_add_gtest(test_cli ${FIV_GTEST_MAIN} test/core/tools/test_cli.cpp)
  target_link_libraries(test_cli fiv_cli)
  catkin_add_gtest(test_conversions ${FIV_GTEST_MAIN} test/nodes/test_conversions.cpp)
  target_link_libraries(test_conversions fiv_ros)
endif()

# ---------------------------------------------------------------------------------------------
# Stages and tools. Each cmake/stages/<name>.cmake defines fiv_core_<name>, its nodelet library,
# tools and tests, and appends its core library to fiv_core. Configure with
# -DFIV_ONLY_STAGES="stereo;flow" to build a subset while developing.
include(${PROJECT_SOURCE_DIR}/cmake/FivStage.cmake)
set(FIV_ONLY_STAGES "" CACHE STRING "Semicolon list of stages to configure (empty = all)")
file(GLOB FIV_STAGE_FILES ${PROJECT_SOURCE_DIR}/cmake/stages/*.cmake)
list(SORT FIV_STAGE_FILES)
foreach(stage_file ${FIV_STAGE_FILES})
  get_filename_component(stage_name ${stage_file} NAME_WE)
  if(FIV_ONLY_STAGES STREQUAL "" OR stage_name IN_LIST FIV_ONLY_STAGES)
    message(STATUS "fluid_in_video: stage ${stage_name}")
    include(${stage_file})
  endif()
endforeach()

install(TARGETS fiv_core_common fiv_ros
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(DIRECTORY include/fluid_in_video/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
# fiv_ros's headers: <fiv_ros/conversions.h> (FIV_ROS_HEADERS, linked into devel above).
install(FILES ${FIV_ROS_HEADERS} DESTINATION ${CATKIN_GLOBAL_INCLUDE_DESTINATION}/fiv_ros)
install(DIRECTORY launch config bags DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
# The scripts the launch files start (node types), with the interpreter catkin found.
# read_mesh_from_bag.py and run_demo.sh: the old names of the fiv_ ones (symlinks), kept as aliases.
catkin_install_python(PROGRAMS scripts/fiv_cloud_player.py scripts/fiv_lockstep_gate.py scripts/fiv_read_mesh_from_bag.py
  scripts/read_mesh_from_bag.py DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(PROGRAMS scripts/fiv_run_demo.sh scripts/run_demo.sh DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
# pipeline_distributed.launch's env-loader, $(find fluid_in_video)/scripts/fiv_env_loader.sh.
install(PROGRAMS scripts/fiv_env_loader.sh DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}/scripts)
