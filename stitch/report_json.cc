#include "stitch/report_json.h"

#include "stitch/panorama_geometry.h"

namespace orientrack::stitch {

nlohmann::ordered_json ToJson(const StitchReport& report, const StitchOptions& options) {
  nlohmann::ordered_json json;
  json["projection"] = PanoramaProjectionName(options.projection);
  json["blend"] = BlendModeName(options.blend);
  json["width_px"] = report.width_px;
  json["height_px"] = report.height_px;
  json["frames"] = report.frames;
  json["frames_used"] = report.frames_used;
  json["frames_skipped"] = report.frames_skipped;
  json["skipped_frames"] = report.skipped_frames;
  json["frames_excluded"] = report.frames_excluded;
  json["megapixels"] = report.megapixels;
  json["covered_fraction"] = report.covered_fraction;
  json["stitch_time_s"] = report.stitch_time_s;
  json["megapixels_per_s"] =
      report.stitch_time_s > 0 ? report.megapixels / report.stitch_time_s : 0.0;
  return json;
}

nlohmann::ordered_json ToJson(const camera::RenderReport& report, const camera::RenderOptions& options) {
  nlohmann::ordered_json json;
  json["frames"] = report.frames;
  json["rate_hz"] = options.rate_hz;
  json["noise_std"] = options.noise_std;
  json["supersampling"] = report.supersampling;
  json["world_width_px"] = report.world_width_px;
  json["camera_rotation_deg"] = {options.camera_rotation_deg.x(), options.camera_rotation_deg.y(),
                                 options.camera_rotation_deg.z()};
  json["time_offset_s"] = options.time_offset_s;
  json["exposure_s"] = options.exposure_s;
  json["max_subviews"] = report.max_subviews;
  json["mean_subviews"] = report.mean_subviews;
  json["frames_at_subview_cap"] = report.frames_at_subview_cap;
  json["render_time_s"] = report.render_time_s;
  return json;
}

}  // namespace orientrack::stitch
