# Benchmarks on real data: built with the project, run by hand or `make bench`, never by ctest.
function(orientrack_bench name)
  orientrack_tool(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE orientrack_tools ${ARGN})
  target_compile_definitions(${name} PRIVATE
      ORIENTRACK_SHARED_DATA_DIR="${ORIENTRACK_SHARED_DATA_DIR}")
endfunction()

orientrack_bench(compare_backends orientrack_io orientrack_estimator orientrack_eval)
orientrack_bench(stitch_bench orientrack_io orientrack_stitch)
orientrack_bench(loo_defaults orientrack_io orientrack_estimator orientrack_eval)
orientrack_bench(vision_frontend_bench orientrack_io orientrack_stitch orientrack_vision)
orientrack_bench(vision_bench orientrack_io orientrack_estimator orientrack_eval orientrack_stitch orientrack_vision)
orientrack_bench(device_calibration_loo orientrack_io orientrack_estimator orientrack_eval)
orientrack_bench(uncertainty_bench orientrack_io orientrack_estimator orientrack_eval)
orientrack_bench(gyro_model_loo orientrack_io orientrack_estimator orientrack_eval)
