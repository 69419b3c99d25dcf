# One executable per tools/*.cc; tools only parse flags and call the libraries.
add_library(orientrack_all INTERFACE)
target_link_libraries(orientrack_all INTERFACE orientrack_io orientrack_manifold orientrack_estimator
                      orientrack_eval orientrack_stitch orientrack_vision gflags glog::glog)
file(GLOB tool_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
foreach(source ${tool_sources})
  get_filename_component(name ${source} NAME_WE)
  orientrack_tool(${name} ${source})
  target_link_libraries(${name} PRIVATE orientrack_all)
endforeach()
