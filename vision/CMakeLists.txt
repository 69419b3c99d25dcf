orientrack_library(orientrack_vision
                   SOURCES feature_tracks.cc frame_features.cc front_end_options.cc
                           guided_matching.cc pair_selection.cc rotation_ransac.cc
                   DEPS orientrack_core orientrack_stitch ${OpenCV_LIBS})
