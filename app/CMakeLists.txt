add_executable(ppsim main.cpp cmd_merge.cpp)
target_link_libraries(ppsim PRIVATE ppsim::core ppsim::montecarlo ppsim::analysis CLI11::CLI11)
