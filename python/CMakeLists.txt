# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# python: the `mcw` Python module (pybind11), built into build/python so that
# `PYTHONPATH=build/python python3 -c "import mcw"` works, and installed into
# the Debian python3 path (PREFIX/lib/python3/dist-packages). It is built for
# the system Python (/usr/bin/python3, Debian's numpy) unless
# -DPython3_EXECUTABLE=... names another; it is skipped, and configure says
# why, when pybind11, the Python headers or numpy are missing.
#
# Sets MCW_PYTHON_MODULE (ON when built), MCW_PYTHON_EXECUTABLE and
# MCW_PYTHON_VERSION (3.11) in the parent scope, for the tests and the .deb.

set(MCW_PYTHON_MODULE OFF PARENT_SCOPE)
if(NOT MCW_PYTHON)
  message(STATUS "mcw: python module skipped (MCW_PYTHON=OFF)")
  return()
endif()
# An instrumented module needs the sanitizer runtime loaded before python
# starts, which an ordinary `import mcw` cannot do.
if(MCW_SANITIZE OR MCW_FUZZ)
  message(STATUS "mcw: python module skipped (not built with MCW_SANITIZE or MCW_FUZZ)")
  return()
endif()
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the mcw module is built for")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
if(NOT Python3_FOUND)
  message(STATUS "mcw: python module skipped (no Python 3 interpreter with its headers: install python3-dev)")
  return()
endif()
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "mcw: python module skipped (pybind11 not found: install pybind11-dev)")
  return()
endif()
execute_process(COMMAND ${Python3_EXECUTABLE} -c "import numpy; print(numpy.__version__)"
  RESULT_VARIABLE _numpy_rc OUTPUT_VARIABLE _numpy_version OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT _numpy_rc EQUAL 0)
  message(STATUS "mcw: python module skipped (${Python3_EXECUTABLE} has no numpy: install python3-numpy)")
  return()
endif()

set(MCW_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING
    "Where `cmake --install` puts the mcw Python module, relative to the prefix (Debian's python3 path)")

pybind11_add_module(mcw_python NO_EXTRAS mcw_module.cc)
target_link_libraries(mcw_python PRIVATE mcw_shared)
target_include_directories(mcw_python PRIVATE ${PROJECT_SOURCE_DIR})
# The module finds libmcw.so.0 where it is installed, relative to itself.
file(RELATIVE_PATH _to_lib /${MCW_PYTHON_INSTALL_DIR} /${CMAKE_INSTALL_LIBDIR})
set_target_properties(mcw_python PROPERTIES
  OUTPUT_NAME mcw
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python
  INSTALL_RPATH "$ORIGIN/${_to_lib}")
install(TARGETS mcw_python LIBRARY DESTINATION ${MCW_PYTHON_INSTALL_DIR} COMPONENT mcw)

message(STATUS "mcw: python module will be built for ${Python3_EXECUTABLE} ${Python3_VERSION} "
               "(numpy ${_numpy_version}), installed in PREFIX/${MCW_PYTHON_INSTALL_DIR}")
set(MCW_PYTHON_MODULE ON PARENT_SCOPE)
set(MCW_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} PARENT_SCOPE)
set(MCW_PYTHON_VERSION ${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR} PARENT_SCOPE)
