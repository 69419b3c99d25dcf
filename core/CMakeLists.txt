# The domain under everything: recording types, units and constants, rotation maths (Eigen only),
# sensor calibration with the rest detector, frame access, atomic file writes, cancellation.
orientrack_library(orientrack_core
                   SOURCES atomic_file.cc calibration.cc camera_frames.cc image_file.cc imu_simulator.cc
                           json_fields.cc
                           nd_array.cc
                           nearest_rotation.cc recordings.cc sha256.cc
                   DEPS Eigen3::Eigen nlohmann_json::nlohmann_json)
