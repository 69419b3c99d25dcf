#include "core/camera_frames.h"

#include <algorithm>
#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace orientrack {

CameraRecording MakeCameraRecording(int rows, int cols, int64_t num_frames) {
  CameraRecording camera;
  camera.frames.dtype = DType::kUint8;
  camera.frames.shape = {rows, cols, 3, num_frames};
  camera.frames.fortran_order = false;
  camera.frames.bytes.assign(static_cast<size_t>(rows) * cols * 3 * num_frames, 0);
  camera.timestamp_s.assign(num_frames, 0.0);
  return camera;
}

namespace {

#if defined(__SSE2__)
// 16 samples x 16 frames of a C-order recording (sample stride `stride` bytes, frames adjacent)
// -> 16 contiguous bytes in each frame's buffer. Four rounds of interleaving row i with row
// i + 8 transpose a 16 x 16 byte matrix.
void Transpose16x16(const uint8_t* in, int64_t stride, uint8_t* const* out, int64_t offset) {
  __m128i x[16], y[16];
  for (int i = 0; i < 16; ++i) {
    x[i] = _mm_loadu_si128(reinterpret_cast<const __m128i*>(in + i * stride));
  }
  for (int round = 0; round < 4; ++round) {
    for (int i = 0; i < 8; ++i) {
      y[2 * i] = _mm_unpacklo_epi8(x[i], x[i + 8]);
      y[2 * i + 1] = _mm_unpackhi_epi8(x[i], x[i + 8]);
    }
    for (int i = 0; i < 16; ++i) x[i] = y[i];
  }
  for (int j = 0; j < 16; ++j) {
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out[j] + offset), x[j]);
  }
}
#endif

}  // namespace

void ExtractFrames(const NdArray& frames, int64_t first, const std::vector<uint8_t*>& dst,
                   int row_begin, int row_end) {
  const int64_t rows = frames.shape[0], cols = frames.shape[1], num_frames = frames.shape[3];
  const int64_t count = static_cast<int64_t>(dst.size());
  const uint8_t* src = frames.bytes.data();
  if (!frames.fortran_order) {
    // offset = ((r * cols + c) * 3 + ch) * K + k: the batch's bytes of one sample are adjacent.
#if defined(__SSE2__)
    if (count % 16 == 0 && (cols * 3) % 16 == 0) {
      for (int64_t r = row_begin; r < row_end; ++r) {
        for (int64_t sample = r * cols * 3; sample < (r + 1) * cols * 3; sample += 16) {
          for (int64_t j = 0; j < count; j += 16) {
            Transpose16x16(src + sample * num_frames + first + j, num_frames, dst.data() + j,
                           sample);
          }
        }
      }
      return;
    }
#endif
    for (int64_t r = row_begin; r < row_end; ++r) {
      for (int64_t c = 0; c < cols; ++c) {
        for (int64_t ch = 0; ch < 3; ++ch) {
          const int64_t sample = (r * cols + c) * 3 + ch;
          const uint8_t* in = src + sample * num_frames + first;
          for (int64_t j = 0; j < count; ++j) dst[j][sample] = in[j];
        }
      }
    }
    return;
  }
  // offset = r + rows * (c + cols * (ch + 3 * k)): one frame is one contiguous block.
  for (int64_t j = 0; j < count; ++j) {
    uint8_t* out = dst[j];
    for (int64_t ch = 0; ch < 3; ++ch) {
      for (int64_t c = 0; c < cols; ++c) {
        const uint8_t* in = src + rows * (c + cols * (ch + 3 * (first + j)));
        for (int64_t r = row_begin; r < row_end; ++r) out[(r * cols + c) * 3 + ch] = in[r];
      }
    }
  }
}

void StoreFrames(const std::vector<const uint8_t*>& src, int64_t first, int row_begin,
                 int row_end, NdArray* frames) {
  const int64_t rows = frames->shape[0], cols = frames->shape[1], num_frames = frames->shape[3];
  const int64_t count = static_cast<int64_t>(src.size());
  uint8_t* dst = frames->bytes.data();
  if (!frames->fortran_order) {
    for (int64_t r = row_begin; r < row_end; ++r) {
      for (int64_t c = 0; c < cols; ++c) {
        for (int64_t ch = 0; ch < 3; ++ch) {
          const int64_t sample = (r * cols + c) * 3 + ch;
          uint8_t* out = dst + sample * num_frames + first;
          for (int64_t j = 0; j < count; ++j) out[j] = src[j][sample];
        }
      }
    }
    return;
  }
  for (int64_t j = 0; j < count; ++j) {
    const uint8_t* in = src[j];
    for (int64_t ch = 0; ch < 3; ++ch) {
      for (int64_t c = 0; c < cols; ++c) {
        uint8_t* out = dst + rows * (c + cols * (ch + 3 * (first + j)));
        for (int64_t r = row_begin; r < row_end; ++r) out[r] = in[(r * cols + c) * 3 + ch];
      }
    }
  }
}

bool ReadFrames(const CameraRecording& camera, int64_t first, const std::vector<uint8_t*>& dst,
                std::string* error) {
  if (camera.decoder != nullptr) return camera.decoder->Decode(first, dst, error);
  ExtractFrames(camera.frames, first, dst, 0, static_cast<int>(camera.frames.shape[0]));
  return true;
}

bool VisitFrames(const CameraRecording& camera,
                 const std::function<bool(int64_t, const uint8_t*, std::string*)>& visit,
                 std::string* error) {
  const size_t frame_bytes =
      static_cast<size_t>(camera.frames.shape[0]) * camera.frames.shape[1] * 3;
  constexpr int64_t kBatch = 64;
  std::vector<std::vector<uint8_t>> buffers(std::min(kBatch, camera.NumFrames()),
                                            std::vector<uint8_t>(frame_bytes));
  for (int64_t first = 0; first < camera.NumFrames(); first += kBatch) {
    const int64_t count = std::min(kBatch, camera.NumFrames() - first);
    std::vector<uint8_t*> dst(count);
    for (int64_t j = 0; j < count; ++j) dst[j] = buffers[j].data();
    if (!ReadFrames(camera, first, dst, error)) return false;
    for (int64_t j = 0; j < count; ++j) {
      if (!visit(first + j, dst[j], error)) return false;
    }
  }
  return true;
}

bool DecodeAllFrames(CameraRecording* camera, std::string* error) {
  if (camera->decoder == nullptr) return true;
  const int rows = static_cast<int>(camera->frames.shape[0]);
  const int cols = static_cast<int>(camera->frames.shape[1]);
  const int64_t num_frames = camera->NumFrames();
  CameraRecording decoded = MakeCameraRecording(rows, cols, num_frames);
  // A batch at a time: StoreFrames writes a C-order batch's bytes of one sample together.
  constexpr int64_t kBatch = 64;
  std::vector<std::vector<uint8_t>> buffers(
      kBatch, std::vector<uint8_t>(static_cast<size_t>(rows) * cols * 3));
  for (int64_t first = 0; first < num_frames; first += kBatch) {
    const int64_t count = std::min(kBatch, num_frames - first);
    std::vector<uint8_t*> dst(count);
    std::vector<const uint8_t*> src(count);
    for (int64_t j = 0; j < count; ++j) src[j] = dst[j] = buffers[j].data();
    if (!camera->decoder->Decode(first, dst, error)) return false;
    StoreFrames(src, first, 0, rows, &decoded.frames);
  }
  camera->frames = std::move(decoded.frames);
  camera->decoder.reset();
  return true;
}

}  // namespace orientrack
