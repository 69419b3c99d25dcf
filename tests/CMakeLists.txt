find_package(GTest REQUIRED)
include(GoogleTest)

# orientrack_test(NAME LIBS...): tests/NAME.cc linked with the module it tests (plus io where it
# reads the shared recordings), so that the dependency graph stays visible.
function(orientrack_test name)
  add_executable(${name} ${name}.cc)
  target_compile_options(${name} PRIVATE ${ORIENTRACK_WARNINGS})
  # Under the sanitizers the test executables compile unoptimised: a third less compile time
  # (residuals_test 56 -> 36 s), while the libraries they test, where the run time goes, keep -O1.
  if(ORIENTRACK_SANITIZE)
    target_compile_options(${name} PRIVATE -O0 ${ORIENTRACK_SANITIZE_NUMERIC})
  endif()
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gmock GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
      ORIENTRACK_SHARED_DATA_DIR="${ORIENTRACK_SHARED_DATA_DIR}"
      ORIENTRACK_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
      ORIENTRACK_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST
                       WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endfunction()

# core
orientrack_test(atomic_file_test orientrack_core)
orientrack_test(sha256_test orientrack_core)
orientrack_test(nd_array_test orientrack_core)
orientrack_test(static_detector_test orientrack_core)
orientrack_test(calibration_test orientrack_core orientrack_io)
orientrack_test(option_error_test orientrack_core)
# io
orientrack_test(bad_inputs_test orientrack_io)
orientrack_test(csv_test orientrack_io)
orientrack_test(parse_number_test orientrack_io)
orientrack_test(json_test orientrack_io)
orientrack_test(load_test orientrack_io)
orientrack_test(mat_file_test orientrack_io)
orientrack_test(pickle_reader_test orientrack_io)
orientrack_test(pickle_writer_test orientrack_io)
# manifold, residuals, estimator, eval
orientrack_test(so3_manifold_test orientrack_manifold)
orientrack_test(residuals_test orientrack_residuals)
orientrack_test(estimator_test orientrack_estimator)
orientrack_test(uncertainty_test orientrack_estimator)
orientrack_test(online_estimator_test orientrack_estimator)
orientrack_test(estimator_options_test orientrack_estimator)
orientrack_test(device_calibration_test orientrack_estimator orientrack_io)
orientrack_test(rotation_averaging_test orientrack_estimator)
orientrack_test(time_offset_search_test orientrack_estimator)
orientrack_test(solve_summary_test orientrack_estimator orientrack_io)
orientrack_test(metrics_test orientrack_eval)
orientrack_test(any_log_test orientrack_estimator orientrack_eval orientrack_io)
orientrack_test(plots_test orientrack_eval)
# stitch
orientrack_test(imu_simulator_test orientrack_core)
orientrack_test(camera_model_test orientrack_stitch opencv_calib3d)
orientrack_test(camera_calibration_test orientrack_camera orientrack_io)
orientrack_test(panorama_test orientrack_stitch)
orientrack_test(camera_simulator_test orientrack_stitch orientrack_io)
orientrack_test(camera_video_test orientrack_camera orientrack_io)
# vision
orientrack_test(rotation_ransac_test orientrack_vision)
orientrack_test(frame_consistency_test orientrack_vision)
orientrack_test(photometric_alignment_test orientrack_vision)
orientrack_test(feature_tracks_test orientrack_vision orientrack_io)
orientrack_test(visual_inertial_test orientrack_vision orientrack_io)
# tools
orientrack_test(interrupt_test orientrack_tools)
orientrack_test(output_paths_test orientrack_tools)

# Shell-level tests of the tools (exit codes, messages, no partial outputs).
# In two parts that ctest runs side by side (the slowest test under the sanitizers).
foreach(part 1 2)
  add_test(NAME tools_bad_input_test_${part}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools_bad_input_test.sh ${CMAKE_BINARY_DIR}/bin
                   ${ORIENTRACK_SHARED_DATA_DIR} ${part}/2)
endforeach()
add_test(NAME tools_behaviour_test
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools_behaviour_test.sh ${CMAKE_BINARY_DIR}/bin)
add_test(NAME vision_tools_test
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vision_tools_test.sh ${CMAKE_BINARY_DIR}/bin)
