# A program that embeds the simulator through the installed package (tests/install/test_install.sh builds it).
cmake_minimum_required(VERSION 3.22)
project(ppsim_consumer LANGUAGES C CXX)  # C: find_dependency(HDF5 COMPONENTS C) try-compiles a C file
set(CMAKE_CXX_STANDARD 20)
find_package(ppsim 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE ppsim::config ppsim::io)
