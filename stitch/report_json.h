// The stitch module's reports as JSON: the one writer of each, used by stitch_panorama and
// render_camera_frames (which add the names of their files) and by the Python package's
// stitch() and render_camera_frames() (which return these objects as dicts).
#ifndef ORIENTRACK_STITCH_REPORT_JSON_H_
#define ORIENTRACK_STITCH_REPORT_JSON_H_

#include <nlohmann/json.hpp>

#include "camera/simulator.h"
#include "stitch/stitcher.h"

namespace orientrack::stitch {

// projection, blend, width_px, height_px, frames (in the recording), frames_used,
// frames_skipped, skipped_frames (their indices), megapixels, covered_fraction, stitch_time_s,
// megapixels_per_s (0 when the stitch took no measurable time).
nlohmann::ordered_json ToJson(const StitchReport& report, const StitchOptions& options);

// frames, rate_hz, noise_std, supersampling, world_width_px, camera_rotation_deg ([x, y, z],
// the rig's rotation vector), time_offset_s, exposure_s, max_subviews, mean_subviews,
// frames_at_subview_cap, render_time_s.
nlohmann::ordered_json ToJson(const camera::RenderReport& report, const camera::RenderOptions& options);

}  // namespace orientrack::stitch

#endif  // ORIENTRACK_STITCH_REPORT_JSON_H_
