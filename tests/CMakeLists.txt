find_package(GTest REQUIRED)
include(GoogleTest)

# One GoogleTest executable per tests/*_test.cc.
file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(source ${test_sources})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_compile_options(${name} PRIVATE ${ORIENTRACK_WARNINGS})
  target_link_libraries(${name} PRIVATE orientrack_all GTest::gtest GTest::gmock GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
      ORIENTRACK_SHARED_DATA_DIR="${ORIENTRACK_SHARED_DATA_DIR}"
      ORIENTRACK_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
      ORIENTRACK_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST
                       WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endforeach()

# Shell-level tests of the tools (exit codes, messages, no partial outputs).
file(GLOB script_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.sh)
foreach(script ${script_tests})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME ${name} COMMAND bash ${script} ${CMAKE_BINARY_DIR}/bin ${ORIENTRACK_SHARED_DATA_DIR})
endforeach()
