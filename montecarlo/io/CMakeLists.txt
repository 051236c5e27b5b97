# ppsim::io: HDF5 (h5), the study file's layout, the single-run output file. On the runtime only, so
# analysis/ can read files without the dispersion driver, and the driver can write without analysis/.
add_library(ppsim_io file_lock.cpp h5.cpp run_output.cpp study_layout.cpp)
add_library(ppsim::io ALIAS ppsim_io)
set_target_properties(ppsim_io PROPERTIES EXPORT_NAME io)
target_link_libraries(ppsim_io PUBLIC ppsim::core ppsim_hdf5 PRIVATE ZLIB::ZLIB)

# The report's Python copy of the layout's names (analysis/report/ppsim_report/layout.py) comes from this program.
add_executable(write_layout_py write_layout_py.cpp)
target_link_libraries(write_layout_py PRIVATE ppsim::io)
