// A restricted unpickler: reads numpy arrays and dicts of them, never executes anything.
//
// Accepted: protocols 0-5; the opcodes a dict of numpy arrays needs (MARK, STOP, PROTO, FRAME,
// dict/tuple/list builders, string/bytes/unicode/int/long/float/bool/None pushes, PUT/GET/MEMOIZE,
// GLOBAL/STACK_GLOBAL, REDUCE, BUILD; numpy never needs NEWOBJ, INST, OBJ, PERSID, EXT or
// out-of-band buffers, so those are refused); the globals
//   numpy.core.multiarray._reconstruct, numpy._core.multiarray._reconstruct, numpy.ndarray,
//   numpy.dtype, numpy.core.numeric._frombuffer, numpy._core.numeric._frombuffer,
//   _codecs.encode (Python 3's latin1 byte strings),
//   numpy.core.multiarray.scalar, numpy._core.multiarray.scalar (numpy scalars, as 0-d arrays),
//   builtins.bytes / __builtin__.bytes with no arguments (Python 3's empty bytes below protocol 3)
// and REDUCE only of those callables with the argument shapes numpy writes. Anything else is an
// error naming the opcode, its byte offset and, for globals, the module and name.
#ifndef ORIENTRACK_IO_PICKLE_H_
#define ORIENTRACK_IO_PICKLE_H_

#include <cstddef>
#include <cstdint>
#include <string>

#include "core/nd_array.h"

namespace orientrack {

// Top level: a dict with string keys, or one bare array (stored under the key ""). Dict values:
// numpy arrays of dtype u1 u2 i2 i4 i8 f4 f8 (either byte order, converted to native; C or Fortran
// order kept in NdArray::fortran_order); Python int, bool and float values become 0-d f8 arrays;
// other values (str, bytes, None, lists, tuples, nested dicts) are skipped. Other dtypes are
// errors. Limits: 100 nested MARKs, 2^20 stack values, 2^20 memo entries, 2^22 objects, rank 32,
// and at most 4x the input size (+1 MiB) copied out of buffers that memo GETs reuse.
//
// Parses a pickle held in memory. `name` prefixes error messages (usually the file path).
// On failure returns false and sets *error to one line, e.g.
//   "evil.p: byte 14: GLOBAL 'os system' is not allowed (only numpy array globals are)".
[[nodiscard]] bool ParsePickle(const uint8_t* data, size_t size, const std::string& name,
                               ArrayDict* arrays, std::string* error);

// Reads the whole file (files over 4 GiB are refused) and parses it; messages start with the path.
[[nodiscard]] bool ReadPickleFile(const std::string& path, ArrayDict* arrays, std::string* error);

// Writes a Python-2-style protocol 0 pickle of a dict of arrays, the layout of the course's
// files (`(dp0`, `S'..'`, `cnumpy.core.multiarray\n_reconstruct`, BUILD). Written to a temporary
// file in the same folder, then renamed.
[[nodiscard]] bool WritePickleProtocol0(const std::string& path, const ArrayDict& arrays,
                                        std::string* error);

// The bytes WritePickleProtocol0 writes, in memory. A dict holding only the key "" is written as
// a bare array. False (with *error naming the key) when an array's bytes do not match its shape.
[[nodiscard]] bool EncodePickleProtocol0(const ArrayDict& arrays, std::string* bytes,
                                         std::string* error);

// Writes a protocol 4 pickle of a dict of arrays, the bytes Python 3's pickle.dumps(d,
// protocol=4) gives for the same numpy arrays (numpy 1.x names): `numpy.core.multiarray
// _reconstruct` + BUILD with the raw data in BINBYTES, so the file is the array bytes plus a
// header of a few hundred bytes. Python 3 loads it with plain pickle.load (Python 2 cannot read
// protocol 4). Keys are written as str (Python reads them as UTF-8). Written to a temporary file
// in the same folder, then renamed.
[[nodiscard]] bool WritePickleProtocol4(const std::string& path, const ArrayDict& arrays,
                                        std::string* error);

// The bytes WritePickleProtocol4 writes, in memory; a dict holding only the key "" is written
// as a bare array. False (with *error naming the key) when an array's bytes do not match its
// shape.
[[nodiscard]] bool EncodePickleProtocol4(const ArrayDict& arrays, std::string* bytes,
                                         std::string* error);

}  // namespace orientrack

#endif  // ORIENTRACK_IO_PICKLE_H_
