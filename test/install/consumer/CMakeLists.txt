# A downstream package built against an install prefix of fluid_in_video alone
# (scripts/check_install_space.sh): the exported headers (core, fiv_ros, messages) and libraries.
cmake_minimum_required(VERSION 3.16)
project(fiv_install_consumer CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(catkin REQUIRED COMPONENTS fluid_in_video)
add_executable(fiv_install_consumer main.cpp)
target_include_directories(fiv_install_consumer PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(fiv_install_consumer ${catkin_LIBRARIES})
