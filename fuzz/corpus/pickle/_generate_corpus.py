#!/usr/bin/env python3
"""Writes small pickles in numpy's layouts without numpy: fake `numpy` modules whose objects
reduce exactly as numpy's ndarray and dtype do, pickled by Python's own pickler at protocols 0-5.

  python3 fuzz/corpus/pickle/_generate_corpus.py OUT_DIR

Used for the fuzz seed corpus (fuzz/corpus/pickle/) and the reader fixtures (tests/data/pickle/).
Values follow value(i) for the flat C-order index i (see tests/pickle_reader_test.cc).
"""
import pickle
import struct
import sys
import types

def install_fake_numpy(core_name):
    numpy = types.ModuleType("numpy")
    core = types.ModuleType(core_name)
    multiarray = types.ModuleType(core_name + ".multiarray")
    numeric = types.ModuleType(core_name + ".numeric")
    for m in (numpy, core, multiarray, numeric):
        sys.modules[m.__name__] = m
    numpy.core = core
    core.multiarray = multiarray
    core.numeric = numeric

    class ndarray:  # only its name is pickled
        pass
    ndarray.__module__ = "numpy"
    ndarray.__qualname__ = "ndarray"
    numpy.ndarray = ndarray

    def _reconstruct(*args):
        raise RuntimeError("never called when pickling")
    _reconstruct.__module__ = multiarray.__name__
    _reconstruct.__qualname__ = "_reconstruct"
    multiarray._reconstruct = _reconstruct

    def _frombuffer(*args):
        raise RuntimeError("never called when pickling")
    _frombuffer.__module__ = numeric.__name__
    _frombuffer.__qualname__ = "_frombuffer"
    numeric._frombuffer = _frombuffer

    class dtype:
        def __init__(self, name, order):
            self.name, self.order = name, order
        def __reduce__(self):
            return (dtype, (self.name, False, True), (3, self.order, None, None, None, -1, -1, 0))
    dtype.__module__ = "numpy"
    dtype.__qualname__ = "dtype"
    numpy.dtype = dtype

    class Array:
        """shape, dtype, Fortran flag and the raw bytes in memory order."""
        def __init__(self, shape, dt, fortran, data):
            self.shape, self.dtype, self.fortran, self.data = shape, dt, fortran, data
        def __reduce_ex__(self, protocol):
            if protocol >= 5:
                order = "F" if self.fortran else "C"
                return (_frombuffer, (pickle.PickleBuffer(bytearray(self.data)), self.dtype,
                                      self.shape, order))
            return (_reconstruct, (ndarray, (0,), b"b"),
                    (1, self.shape, self.dtype, self.fortran, self.data))
    return dtype, Array

FORMATS = {"u1": "B", "u2": "H", "i2": "h", "i4": "i", "i8": "q", "f4": "f", "f8": "d"}

def value(name, i):
    """The element at flat C-order index i (exact in every dtype)."""
    if name[0] == "f":
        return i * 0.5 - 3.25
    if name[0] == "i":
        return i * 7 - 40
    return (i * 3) % (256 if name == "u1" else 65536)

def make_array(dtype_cls, Array, name, order, shape, fortran, cache):
    count = 1
    for n in shape:
        count *= n
    c_values = [value(name, i) for i in range(count)]
    if fortran:  # memory order: first index fastest
        strides, s = [], 1
        for n in shape:
            strides.append(s)
            s *= n
        c_strides, s = [0] * len(shape), 1
        for d in reversed(range(len(shape))):
            c_strides[d] = s
            s *= shape[d]
        memory = [0] * count
        for i in range(count):
            rem, f = i, 0
            for d in range(len(shape)):
                idx = rem // c_strides[d]
                rem %= c_strides[d]
                f += idx * strides[d]
            memory[f] = c_values[i]
    else:
        memory = c_values
    endian = ">" if order == ">" else "<"
    data = struct.pack(endian + FORMATS[name] * count, *memory)
    key = (name, order)
    if key not in cache:  # numpy's builtin dtypes are singletons: pickled once, then memo refs
        cache[key] = dtype_cls(name, order)
    return Array(tuple(shape), cache[key], fortran, data)

def main(out_dir):
    for core in ("numpy.core", "numpy._core"):
        dtype_cls, Array = install_fake_numpy(core)
        tag = "np1" if core == "numpy.core" else "np2"
        cases = []  # (file name, protocol, object)
        for protocol in range(6):
            cache = {}
            arrays = {
                "vals": make_array(dtype_cls, Array, "u2", "<", (6, 7), True, cache),
                "ts": make_array(dtype_cls, Array, "f8", "<", (1, 7), False, cache),
                "cam": make_array(dtype_cls, Array, "u1", "|", (4, 5, 3, 2), True, cache),
                "big": make_array(dtype_cls, Array, "i4", ">", (2, 3, 4), False, cache),
                "f32": make_array(dtype_cls, Array, "f4", "<", (5,), False, cache),
                "i16": make_array(dtype_cls, Array, "i2", ">", (3, 2), True, cache),
                "i64": make_array(dtype_cls, Array, "i8", "<", (2, 2), False, cache),
                "scalar": make_array(dtype_cls, Array, "f8", "<", (), False, cache),
                "count": 3,
                "rate": 100.5,
                "name": "imu",
            }
            cases.append(("mixed_p%d_%s.p" % (protocol, tag), protocol, arrays))
            cases.append(("bare_p%d_%s.p" % (protocol, tag), protocol,
                          make_array(dtype_cls, Array, "f8", "<", (1, 9), False, {})))
        for name, protocol, obj in cases:
            with open("%s/%s" % (out_dir, name), "wb") as f:
                pickle.dump(obj, f, protocol=protocol)

if __name__ == "__main__":
    main(sys.argv[1])
