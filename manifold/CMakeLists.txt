# The Ceres manifold of the orientation blocks; the Eigen-only SO(3) maths it uses are in core/.
orientrack_library(orientrack_manifold SOURCES so3_manifold.cc DEPS orientrack_core Ceres::ceres)
