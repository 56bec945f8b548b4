# The package as a ROS user gets it (issue 19): package.xml against the code, the install space
# on its own. Needs every stage (a full configure).
if(CATKIN_ENABLE_TESTING)
  add_test(NAME package_xml COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/check_package_xml.py
                                    ${PROJECT_SOURCE_DIR})
endif()

# cmake --install into a fresh prefix, then from that prefix alone: rospack, node types, nodelet
# libraries, the env loader, fiv_batch's config, a downstream package, and the input:=stereo
# pipeline rostest (scripts/check_install_space.sh; its other inputs by hand: docs/bagtools.md).
if(CATKIN_ENABLE_TESTING AND FIV_ONLY_STAGES STREQUAL "")
  add_test(NAME install_space
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/check_install_space.sh ${CMAKE_BINARY_DIR}
                   ${CMAKE_BINARY_DIR}/install_check stereo)
  set_tests_properties(install_space PROPERTIES TIMEOUT 600)
endif()
