// Where a world direction lands in the panorama, and back.
//
// Continuous panorama coordinates (u, v): pixel (row i, column j) spans [j, j + 1) x [i, i + 1),
// its centre is (j + 0.5, i + 0.5).
//   u = (pi - azimuth_world) / (2 pi) * W,  azimuth = atan2(y, x)  (both projections)
//   equirectangular: v = (pi/2 - elevation) / pi * H,  H = W / 2,  elevation = asin(z)
//   cylindrical:     v = (tan(e_max) - tan(elevation)) / (2 tan(e_max)) * H,
//                    H = round(W tan(e_max) / pi) (square pixels at the horizon)
// The photographs in shared/data/panorama/ follow the equirectangular convention.
#ifndef ORIENTRACK_STITCH_PANORAMA_GEOMETRY_H_
#define ORIENTRACK_STITCH_PANORAMA_GEOMETRY_H_

#include <string>
#include <vector>

#include <Eigen/Core>

namespace orientrack::stitch {

enum class PanoramaProjection { kEquirectangular, kCylindrical };
const char* PanoramaProjectionName(PanoramaProjection projection);
[[nodiscard]] bool ParsePanoramaProjection(const std::string& name,
                                           PanoramaProjection* projection);

class PanoramaGeometry {
 public:
  // width_px even and >= 8; max_elevation_rad in (0, pi/2) (cylindrical only). CHECKed: the
  // callers validate their options first.
  PanoramaGeometry(PanoramaProjection projection, int width_px, double max_elevation_rad);

  PanoramaProjection projection() const { return projection_; }
  int width_px() const { return width_px_; }
  int height_px() const { return height_px_; }
  double max_elevation_rad() const { return max_elevation_rad_; }

  double ColumnOfAzimuth(double azimuth_rad) const;   // u, in (0, W] for azimuth in [-pi, pi)
  double AzimuthOfColumn(double u) const;
  double RowOfElevation(double elevation_rad) const;  // v; outside [0, H] beyond the extent
  double ElevationOfRow(double v) const;
  // Unit world ray through continuous coordinates (u, v), and the inverse (false if the ray is
  // outside the panorama's vertical extent).
  Eigen::Vector3d RayOfPixel(double u, double v) const;
  bool PixelOfRay(const Eigen::Vector3d& ray_world, double* u, double* v) const;

  // Per column and per row trigonometry at pixel centres (the inner loops' tables).
  const std::vector<float>& cos_azimuth() const { return cos_azimuth_; }
  const std::vector<float>& sin_azimuth() const { return sin_azimuth_; }
  const std::vector<float>& cos_elevation() const { return cos_elevation_; }
  const std::vector<float>& sin_elevation() const { return sin_elevation_; }

 private:
  PanoramaProjection projection_;
  int width_px_;
  int height_px_;
  double max_elevation_rad_;
  double tan_max_elevation_;
  std::vector<float> cos_azimuth_, sin_azimuth_, cos_elevation_, sin_elevation_;
};

}  // namespace orientrack::stitch

#endif  // ORIENTRACK_STITCH_PANORAMA_GEOMETRY_H_
