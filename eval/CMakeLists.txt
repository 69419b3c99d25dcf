file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
orientrack_library(orientrack_eval SOURCES ${sources} DEPS orientrack_io orientrack_manifold)
