# Benchmarks on real data: built with the project, run by hand or `make bench`, never by ctest.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
foreach(source ${bench_sources})
  get_filename_component(name ${source} NAME_WE)
  orientrack_tool(${name} ${source})
  target_link_libraries(${name} PRIVATE orientrack_all)
  target_compile_definitions(${name} PRIVATE
      ORIENTRACK_SHARED_DATA_DIR="${ORIENTRACK_SHARED_DATA_DIR}")
endforeach()
