// MATLAB v5 files through libmatio: numeric variables as NdArray.
#ifndef ORIENTRACK_IO_MAT_FILE_H_
#define ORIENTRACK_IO_MAT_FILE_H_

#include <string>

#include "core/nd_array.h"

namespace orientrack {

// Reads every numeric (non-struct, non-cell, non-sparse) variable of a .mat file. Arrays keep
// MATLAB's shape and are fortran_order. Errors name the file and variable.
[[nodiscard]] bool ReadMatFile(const std::string& path, ArrayDict* arrays, std::string* error);

}  // namespace orientrack

#endif  // ORIENTRACK_IO_MAT_FILE_H_
