# Layout.PythonIsGenerated: the committed analysis/report/ppsim_report/layout.py is what write_layout_py makes of
# montecarlo/io/study_layout.hpp now. Run as cmake -DGENERATOR=… -DCOMMITTED=… -DOUT=… -P check_layout_py.cmake.
execute_process(COMMAND ${GENERATOR} ${OUT} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${GENERATOR} ${OUT} failed (${rc})")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${OUT} ${COMMITTED} RESULT_VARIABLE differs)
if(NOT differs EQUAL 0)
  message(FATAL_ERROR "${COMMITTED} differs from what montecarlo/io/study_layout.hpp gives (${OUT}); regenerate it:\n"
                      "  build/bin/write_layout_py analysis/report/ppsim_report/layout.py")
endif()
