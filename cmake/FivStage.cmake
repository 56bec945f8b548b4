# Helpers for cmake/stages/<name>.cmake. Each stage owns its file and never edits another's.
#
#   fiv_add_core_library(<stage> SOURCES ... [LIBS ...])
#       ROS-free library fiv_core_<stage> (links fiv_core_common), added to the fiv_core umbrella.
#   fiv_add_nodelet(<target> CLASS <pkg/Class> SOURCES ... [LIBS ...] [NODE <exe> [NODE_ALIAS <old>]])
#       Nodelet library <target> (links fiv_ros); with NODE, a standalone executable that loads
#       the same nodelet in-process (rosrun fluid_in_video <exe>); NODE_ALIAS, an old name of it
#       kept as a symlink beside it (devel and install). Register the class in nodelet_plugins.xml.
#   fiv_add_tool(<exe> SOURCES ... [LIBS ...])            links fiv_cli (src/tools/common/cli.h)
#   fiv_add_unit_test(<name> SOURCES ... [LIBS ...])      gtest, no roscore
#   fiv_add_integration_test(<file.test> [ARGS ...] [DEPENDENCIES ...])   rostest
#   fiv_find_openvdb()   TBB and OpenVDB (targets TBB::tbb, OpenVDB::openvdb), any architecture

function(fiv_add_core_library stage)
  cmake_parse_arguments(A "" "" "SOURCES;LIBS" ${ARGN})
  add_library(fiv_core_${stage} SHARED ${A_SOURCES})
  target_link_libraries(fiv_core_${stage} PUBLIC fiv_core_common ${A_LIBS})
  target_link_libraries(fiv_core INTERFACE fiv_core_${stage})
  install(TARGETS fiv_core_${stage} LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
endfunction()

function(fiv_add_nodelet target)
  cmake_parse_arguments(A "" "CLASS;NODE;NODE_ALIAS" "SOURCES;LIBS" ${ARGN})
  add_library(${target} SHARED ${A_SOURCES})
  target_link_libraries(${target} PUBLIC fiv_ros ${A_LIBS})
  add_dependencies(${target} ${PROJECT_NAME}_generate_messages_cpp)
  if(TARGET ${PROJECT_NAME}_gencfg)
    add_dependencies(${target} ${PROJECT_NAME}_gencfg)
  endif()
  install(TARGETS ${target} LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
  if(A_NODE)
    add_executable(${A_NODE} ${PROJECT_SOURCE_DIR}/src/nodes/standalone_node.cpp)
    target_compile_definitions(${A_NODE} PRIVATE FIV_NODELET_CLASS="${A_CLASS}")
    target_link_libraries(${A_NODE} fiv_ros fiv_cli ${catkin_LIBRARIES})
    add_dependencies(${A_NODE} ${target})
    install(TARGETS ${A_NODE} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  endif()
  if(A_NODE AND A_NODE_ALIAS)
    add_custom_command(TARGET ${A_NODE} POST_BUILD
      COMMAND ${CMAKE_COMMAND} -E create_symlink ${A_NODE} $<TARGET_FILE_DIR:${A_NODE}>/${A_NODE_ALIAS})
    set(bin "${CMAKE_INSTALL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION}")
    install(CODE "execute_process(COMMAND \"${CMAKE_COMMAND}\" -E create_symlink ${A_NODE} \"\$ENV{DESTDIR}${bin}/${A_NODE_ALIAS}\")")
  endif()
endfunction()

function(fiv_add_tool exe)
  cmake_parse_arguments(A "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${exe} ${A_SOURCES})
  target_link_libraries(${exe} fiv_ros fiv_cli ${A_LIBS})
  add_dependencies(${exe} ${PROJECT_NAME}_generate_messages_cpp)
  install(TARGETS ${exe} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endfunction()

function(fiv_add_unit_test name)
  if(NOT CATKIN_ENABLE_TESTING)
    return()
  endif()
  cmake_parse_arguments(A "" "" "SOURCES;LIBS" ${ARGN})
  catkin_add_gtest(${name} ${FIV_GTEST_MAIN} ${A_SOURCES})
  target_link_libraries(${name} ${A_LIBS})
  target_compile_definitions(${name} PRIVATE FIV_SHARED_DATA_DIR="${FIV_SHARED_DATA_DIR}"
                             FIV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endfunction()

function(fiv_add_integration_test file)
  if(NOT CATKIN_ENABLE_TESTING)
    return()
  endif()
  cmake_parse_arguments(A "" "" "ARGS;DEPENDENCIES" ${ARGN})
  add_rostest(${file} ARGS ${A_ARGS} DEPENDENCIES ${A_DEPENDENCIES})
endfunction()

# Debian puts FindOpenVDB.cmake under the multiarch library folder (lib/<triplet>/cmake/OpenVDB).
macro(fiv_find_openvdb)
  find_package(TBB CONFIG REQUIRED)
  find_path(FIV_OPENVDB_MODULE_DIR FindOpenVDB.cmake
    PATH_SUFFIXES lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB lib/cmake/OpenVDB lib64/cmake/OpenVDB)
  if(NOT FIV_OPENVDB_MODULE_DIR IN_LIST CMAKE_MODULE_PATH)
    list(APPEND CMAKE_MODULE_PATH ${FIV_OPENVDB_MODULE_DIR})
  endif()
  find_package(OpenVDB REQUIRED)
endmacro()
