# The package as a ROS user gets it (issue 19): package.xml against the code, the install space
# on its own. Needs every stage (a full configure).
if(CATKIN_ENABLE_TESTING)
  add_test(NAME package_xml COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/check_package_xml.py
                                    ${PROJECT_SOURCE_DIR})
endif()

# The install (DESTDIR staging into a temporary folder) on its own, from that prefix alone: rospack, node types, nodelet
# libraries, the env loader, fiv_batch's config, a downstream package, the pipeline rostest of each
# input:= (stereo, pointcloud, multicam), and the launch of each swap of the stereo input (sgbm,
# mog2, flow, honey, smoke) resolved from the prefix without running it: their rostests run from the
# devel space, and five more pipeline runs would cost CI about 8 minutes (scripts/check_install_space.sh).
if(CATKIN_ENABLE_TESTING AND FIV_ONLY_STAGES STREQUAL "")
  add_test(NAME install_space
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/check_install_space.sh ${CMAKE_BINARY_DIR} "" "stereo pointcloud multicam")
  set_tests_properties(install_space PROPERTIES TIMEOUT 900)
endif()

# pipeline.launch's export_dir, max_disparity, estimate_gravity and per-stage config arguments
# reach the nodes' parameters (roslaunch --dump-params).
if(CATKIN_ENABLE_TESTING)
  add_test(NAME pipeline_launch_args
           COMMAND ${CATKIN_DEVEL_PREFIX}/env.sh ${PROJECT_SOURCE_DIR}/test/pipeline/check_pipeline_launch_args.sh)
endif()

# Every command line of README.md and docs/*.md parses (--parse-only), names only flags its tool
# has, the cheap ones run (scripts/check_doc_commands.py).
if(CATKIN_ENABLE_TESTING AND FIV_ONLY_STAGES STREQUAL "")
  add_test(NAME doc_commands
           COMMAND ${CATKIN_DEVEL_PREFIX}/env.sh /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/check_doc_commands.py
                   ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(doc_commands PROPERTIES TIMEOUT 600)
endif()
