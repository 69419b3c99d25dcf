# Benchmarks on real data: built with the project, run by hand or `make bench`, never by ctest.
function(orientrack_bench name)
  orientrack_tool(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE orientrack_tools ${ARGN})
  target_compile_definitions(${name} PRIVATE
      ORIENTRACK_SHARED_DATA_DIR="${ORIENTRACK_SHARED_DATA_DIR}")
endfunction()

# Rendered camera cases and their scores, shared by the vision benches.
add_library(orientrack_bench_vision STATIC vision_cases.cc)
target_link_libraries(orientrack_bench_vision PUBLIC orientrack_io orientrack_stitch)
target_include_directories(orientrack_bench_vision PUBLIC ${PROJECT_SOURCE_DIR})

orientrack_bench(compare_backends orientrack_io orientrack_estimator orientrack_eval)
orientrack_bench(stitch_bench orientrack_io orientrack_stitch)
orientrack_bench(loo_defaults orientrack_io orientrack_estimator orientrack_eval)
orientrack_bench(vision_frontend_bench orientrack_bench_vision orientrack_io orientrack_stitch
                 orientrack_vision)
orientrack_bench(vision_bench orientrack_bench_vision orientrack_io orientrack_estimator orientrack_eval
                 orientrack_stitch orientrack_vision)
orientrack_bench(camera_fault_bench orientrack_bench_vision orientrack_io orientrack_estimator
                 orientrack_stitch orientrack_vision)
orientrack_bench(device_calibration_loo orientrack_io orientrack_estimator orientrack_eval)
orientrack_bench(uncertainty_bench orientrack_io orientrack_estimator orientrack_eval)
orientrack_bench(gyro_model_loo orientrack_io orientrack_estimator orientrack_eval)
orientrack_bench(online_bench orientrack_io orientrack_estimator orientrack_eval)
