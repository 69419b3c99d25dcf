# The Python package (issue 12): the pybind11 module _orientrack over the libraries and the thin
# Python layer python/orientrack/*.py, assembled in ${CMAKE_BINARY_DIR}/python/orientrack so that
# PYTHONPATH=build/python python3 -c "import orientrack" works after `cmake --build build`.
# Built when pybind11 (Debian pybind11-dev) and the Python headers (python3-dev) are found.

# One interpreter, chosen the same way everywhere: Debian's /usr/bin/python3 (the one with
# python3-numpy and python3-pytest) unless -DPython3_EXECUTABLE=... says otherwise.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the orientrack package")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "orientrack Python package: not built (needs pybind11-dev and python3-dev; "
                 "-DORIENTRACK_BUILD_PYTHON=OFF silences this)")
  return()
endif()
message(STATUS "orientrack Python package: for ${Python3_EXECUTABLE} (${Python3_VERSION}), "
               "pybind11 ${pybind11_VERSION}")

set(ORIENTRACK_PYTHON_PACKAGE_DIR ${CMAKE_BINARY_DIR}/python/orientrack)

# Two translation units: pybind11 compiles slowly. No link-time optimisation (pybind11's default
# in Release): the work is in the libraries, and it only lengthens the link.
set(CMAKE_INTERPROCEDURAL_OPTIMIZATION OFF)
pybind11_add_module(_orientrack MODULE src/module.cc src/computations.cc)
target_compile_options(_orientrack PRIVATE ${ORIENTRACK_WARNINGS})
target_link_libraries(_orientrack PRIVATE orientrack_io orientrack_estimator orientrack_eval
                                          orientrack_stitch orientrack_vision)
# The static libraries' symbols stay inside the module (no clash with other extension modules).
target_link_options(_orientrack PRIVATE -Wl,--exclude-libs,ALL)
set_target_properties(_orientrack PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${ORIENTRACK_PYTHON_PACKAGE_DIR})

# The Python layer, copied next to the module (re-copied whenever a file changes: configure_file
# makes it a configure dependency).
set(ORIENTRACK_PYTHON_SOURCES orientrack/__init__.py)
foreach(source ${ORIENTRACK_PYTHON_SOURCES})
  configure_file(${source} ${CMAKE_BINARY_DIR}/python/${source} COPYONLY)
endforeach()

# Install: `cmake --install build --component python` puts the package into this folder. Default:
# the interpreter's platlib, where pip installs (Debian: /usr/local/lib/python3.X/dist-packages;
# FindPython's Python3_SITEARCH is dpkg's /usr/lib/python3/dist-packages). For one user:
# -DORIENTRACK_PYTHON_INSTALL_DIR=$(python3 -m site --user-site).
if(NOT ORIENTRACK_PYTHON_INSTALL_DIR)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import sysconfig; print(sysconfig.get_path('platlib'))"
                  OUTPUT_VARIABLE ORIENTRACK_PYTHON_PLATLIB OUTPUT_STRIP_TRAILING_WHITESPACE
                  RESULT_VARIABLE ORIENTRACK_PYTHON_PLATLIB_FAILED)
  if(ORIENTRACK_PYTHON_PLATLIB_FAILED OR NOT ORIENTRACK_PYTHON_PLATLIB)
    set(ORIENTRACK_PYTHON_PLATLIB "${Python3_SITEARCH}")
  endif()
  set(ORIENTRACK_PYTHON_INSTALL_DIR "${ORIENTRACK_PYTHON_PLATLIB}")
endif()
set(ORIENTRACK_PYTHON_INSTALL_DIR "${ORIENTRACK_PYTHON_INSTALL_DIR}" CACHE PATH
    "Where `cmake --install --component python` puts the orientrack package (a site-packages folder)")
install(TARGETS _orientrack LIBRARY DESTINATION ${ORIENTRACK_PYTHON_INSTALL_DIR}/orientrack
        COMPONENT python)
install(FILES ${ORIENTRACK_PYTHON_SOURCES} DESTINATION ${ORIENTRACK_PYTHON_INSTALL_DIR}/orientrack
        COMPONENT python)

# The pytest suite under ctest (and so `make test` and CI).
if(ORIENTRACK_BUILD_TESTS)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import numpy, pytest"
                  RESULT_VARIABLE ORIENTRACK_PYTEST_MISSING OUTPUT_QUIET ERROR_QUIET)
  if(ORIENTRACK_PYTEST_MISSING)
    message(WARNING "orientrack Python package: ${Python3_EXECUTABLE} lacks numpy or pytest "
                    "(python3-numpy, python3-pytest): python_test not added")
  else()
    add_test(NAME python_test
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                     ${CMAKE_CURRENT_SOURCE_DIR}/tests)
    set_tests_properties(python_test PROPERTIES
        TIMEOUT 300
        ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;ORIENTRACK_BIN_DIR=${CMAKE_BINARY_DIR}/bin;ORIENTRACK_SOURCE_DIR=${CMAKE_SOURCE_DIR};ORIENTRACK_SHARED_DATA_DIR=${ORIENTRACK_SHARED_DATA_DIR};PYTHONDONTWRITEBYTECODE=1")
  endif()
endif()
