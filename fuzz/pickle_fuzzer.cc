// libFuzzer target for the restricted unpickler: arbitrary bytes must give true or false with an
// error, never a crash, a hang or an allocation beyond the input's size. What parses must also
// survive a trip through the protocol 0 and protocol 4 writers unchanged.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "io/pickle.h"

namespace {

[[noreturn]] void Die(const char* what, const std::string& detail) {
  std::fprintf(stderr, "pickle_fuzzer: %s: %s\n", what, detail.c_str());
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  orientrack::ArrayDict arrays;
  std::string error;
  if (!orientrack::ParsePickle(data, size, "fuzz.p", &arrays, &error)) {
    if (error.empty() || error.compare(0, 8, "fuzz.p: ") != 0) Die("bad error message", error);
    return 0;
  }
  for (const auto& [key, array] : arrays) {
    const int64_t expected = array.NumElements() * orientrack::DTypeSize(array.dtype);
    if (static_cast<int64_t>(array.bytes.size()) != expected) Die("size mismatch", key);
  }
  using Encoder = bool (*)(const orientrack::ArrayDict&, std::string*, std::string*);
  for (const Encoder encode :
       {&orientrack::EncodePickleProtocol0, &orientrack::EncodePickleProtocol4}) {
    std::string bytes;
    if (!encode(arrays, &bytes, &error)) Die("encode failed", error);
    orientrack::ArrayDict again;
    if (!orientrack::ParsePickle(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(),
                                 "again.p", &again, &error)) {
      Die("re-parse failed", error);
    }
    if (again.size() != arrays.size()) Die("key count changed", std::to_string(again.size()));
    for (const auto& [key, array] : arrays) {
      const auto found = again.find(key);
      if (found == again.end()) Die("key lost", key);
      if (found->second.dtype != array.dtype || found->second.shape != array.shape ||
          found->second.bytes != array.bytes) {
        Die("array changed", key);
      }
    }
  }
  return 0;
}
