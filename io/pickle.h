// A restricted unpickler: reads numpy arrays and dicts of them, never executes anything.
//
// Accepted: protocols 0-5; the opcodes a dict of numpy arrays needs (MARK, STOP, PROTO, FRAME,
// dict/tuple/list builders, string/bytes/unicode/int/long/float/bool/None pushes, PUT/GET/MEMOIZE,
// GLOBAL/STACK_GLOBAL, REDUCE, BUILD, NEWOBJ where needed); the globals
//   numpy.core.multiarray._reconstruct, numpy._core.multiarray._reconstruct, numpy.ndarray,
//   numpy.dtype, numpy.core.numeric._frombuffer, numpy._core.numeric._frombuffer,
//   _codecs.encode (Python 3's latin1 byte strings)
// and REDUCE only of those callables with the argument shapes numpy writes. Anything else is an
// error naming the opcode, its byte offset and, for globals, the module and name.
#ifndef ORIENTRACK_IO_PICKLE_H_
#define ORIENTRACK_IO_PICKLE_H_

#include <cstddef>
#include <cstdint>
#include <string>

#include "io/nd_array.h"

namespace orientrack {

// Parses a pickle held in memory. `name` prefixes error messages (usually the file path).
// On failure returns false and sets *error to one line, e.g.
//   "evil.p: byte 14: GLOBAL 'os system' is not allowed (only numpy array globals are)".
[[nodiscard]] bool ParsePickle(const uint8_t* data, size_t size, const std::string& name,
                               ArrayDict* arrays, std::string* error);

[[nodiscard]] bool ReadPickleFile(const std::string& path, ArrayDict* arrays, std::string* error);

// Writes a Python-2-style protocol 0 pickle of a dict of arrays, the layout of the course's
// files (`(dp0`, `S'..'`, `cnumpy.core.multiarray\n_reconstruct`, BUILD). Written to a temporary
// file in the same folder, then renamed.
[[nodiscard]] bool WritePickleProtocol0(const std::string& path, const ArrayDict& arrays,
                                        std::string* error);

}  // namespace orientrack

#endif  // ORIENTRACK_IO_PICKLE_H_
