# The vision front end (OpenCV inside, bearings out) and the visual-inertial facade that joins
# it to the estimator.
orientrack_library(orientrack_vision
                   SOURCES feature_tracks.cc frame_features.cc front_end_options.cc
                           guided_matching.cc pair_selection.cc rotation_ransac.cc
                           visual_inertial.cc frame_consistency.cc photometric_alignment.cc
                   DEPS orientrack_core orientrack_camera orientrack_estimator ${OpenCV_LIBS})
