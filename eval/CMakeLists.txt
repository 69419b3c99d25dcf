orientrack_library(orientrack_eval SOURCES metrics.cc plots.cc DEPS orientrack_core)
