file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
orientrack_library(orientrack_io SOURCES ${sources} DEPS Eigen3::Eigen PkgConfig::MATIO
                   nlohmann_json::nlohmann_json)
