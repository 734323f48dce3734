# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# release: what `cmake --install` puts under a prefix, and the .deb CPack makes
# of it (`cpack -G DEB` in the build folder; scripts/package runs both).
#
#   bin/mcw, bin/mcwd                 the programs (RPATH $ORIGIN/../lib)
#   lib/libmcw.so.0[.x.y]             the codec (SONAME libmcw.so.0)
#   lib/libmcw_ceres.so               its Ceres refinement, loaded by encodes only
#   include/mcw/mcw.h (+ io/)       its public header and what it includes
#   include/mcw/heap.h                process set-up for programs (KeepBuffersAllocated)
#   lib/cmake/mcw/                    find_package(mcw) -> mcw::mcw
#   lib/pkgconfig/mcw.pc              pkg-config --cflags --libs mcw
#   lib/python3/dist-packages/mcw.*.so  the Python module (python/; when built)
#   share/man/man1/mcw.1, man8/mcwd.8
#   lib/systemd/system/mcwd.service   ExecStart= names the prefix's bin/mcwd
#   lib/sysusers.d/mcwd.conf          the mcwd system user
#   etc/mcwd/mcwd.toml                example settings (/etc/mcwd for prefix /usr)
#   share/doc/mcw/                    README, LICENSE, the sample and its attribution,
#                                     examples/ (mcwd.toml, a tmpfiles.d entry for its folders)

# The shared library: the objects of the four static libraries.
add_library(mcw_shared SHARED $<TARGET_OBJECTS:mcw_base> $<TARGET_OBJECTS:mcw_io> $<TARGET_OBJECTS:mcw_kernels> $<TARGET_OBJECTS:mcw_pipeline>)
target_link_libraries(mcw_shared PRIVATE mcw_pipeline mcw_io mcw_kernels mcw_base)
target_include_directories(mcw_shared INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                                $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(mcw_shared PROPERTIES
  OUTPUT_NAME mcw
  EXPORT_NAME mcw
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
add_library(mcw::mcw ALIAS mcw_shared)

set(MCW_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/mcw)
install(TARGETS mcw mcwd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT mcw)
install(TARGETS mcw_shared EXPORT mcwTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT mcw NAMELINK_COMPONENT mcw)
# The Ceres refinement module, beside libmcw.so: loaded from there by the
# first encode that refines clusters (pipeline/model/refiner.h).
install(TARGETS mcw_ceres LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT mcw)
install(FILES ${PROJECT_SOURCE_DIR}/pipeline/mcw.h ${PROJECT_SOURCE_DIR}/pipeline/heap.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/mcw COMPONENT mcw)
install(FILES ${PROJECT_SOURCE_DIR}/base/status.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/mcw/base COMPONENT mcw)
install(FILES ${PROJECT_SOURCE_DIR}/io/io.h
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/mcw/io COMPONENT mcw)

include(CMakePackageConfigHelpers)
install(EXPORT mcwTargets NAMESPACE mcw:: DESTINATION ${MCW_INSTALL_CMAKEDIR} FILE mcwTargets.cmake COMPONENT mcw)
configure_package_config_file(mcwConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/mcwConfig.cmake
  INSTALL_DESTINATION ${MCW_INSTALL_CMAKEDIR})
# 0.x: a new minor release may change the API, so only the same minor matches.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/mcwConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/mcwConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/mcwConfigVersion.cmake
  DESTINATION ${MCW_INSTALL_CMAKEDIR} COMPONENT mcw)
configure_file(mcw.pc.in ${CMAKE_CURRENT_BINARY_DIR}/mcw.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/mcw.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig COMPONENT mcw)

# Programs find the library beside them, wherever the prefix is.
set_target_properties(mcw mcwd PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

install(FILES ${PROJECT_SOURCE_DIR}/docs/man/mcw.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1 COMPONENT mcw)
install(FILES ${PROJECT_SOURCE_DIR}/docs/man/mcwd.8 DESTINATION ${CMAKE_INSTALL_MANDIR}/man8 COMPONENT mcw)
install(FILES ${PROJECT_SOURCE_DIR}/README.md ${PROJECT_SOURCE_DIR}/LICENSE
  DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT mcw)
install(FILES ${PROJECT_SOURCE_DIR}/tests/data/SOURCES.md DESTINATION ${CMAKE_INSTALL_DOCDIR}/sample
  RENAME ATTRIBUTION.md COMPONENT mcw)
install(FILES ${PROJECT_SOURCE_DIR}/tests/data/fox.pc2 ${PROJECT_SOURCE_DIR}/tests/data/fox.obj
  DESTINATION ${CMAKE_INSTALL_DOCDIR}/sample COMPONENT mcw)
install(FILES ${PROJECT_SOURCE_DIR}/service/deploy/mcwd.sysusers.conf DESTINATION lib/sysusers.d RENAME mcwd.conf
  COMPONENT mcw)
# An example only: a package must not make folders under /srv on every host.
install(FILES ${PROJECT_SOURCE_DIR}/service/deploy/mcwd.tmpfiles.conf ${PROJECT_SOURCE_DIR}/service/deploy/mcwd.toml
  DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples COMPONENT mcw)

# The unit names the installed mcwd and its settings, so it is written at
# install time, when the prefix is known (cmake --install --prefix P, or
# cpack's /usr). Prefix /usr puts the settings in /etc, as Debian does.
install(CODE "
  set(_prefix \"\${CMAKE_INSTALL_PREFIX}\")
  if(_prefix STREQUAL \"/usr\")
    set(_etc \"/etc\")
  else()
    set(_etc \"\${_prefix}/etc\")
  endif()
  set(MCW_BINDIR \"\${_prefix}/${CMAKE_INSTALL_BINDIR}\")
  set(MCW_SYSCONFDIR \"\${_etc}\")
  configure_file(\"${PROJECT_SOURCE_DIR}/service/deploy/mcwd.service.in\"
                 \"${CMAKE_CURRENT_BINARY_DIR}/install-unit/mcwd.service\" @ONLY)
  file(INSTALL DESTINATION \"\${_prefix}/lib/systemd/system\" TYPE FILE
       FILES \"${CMAKE_CURRENT_BINARY_DIR}/install-unit/mcwd.service\")
  file(INSTALL DESTINATION \"\${_etc}/mcwd\" TYPE FILE FILES \"${PROJECT_SOURCE_DIR}/service/deploy/mcwd.toml\")
" COMPONENT mcw)

# The .deb: cpack -G DEB in the build folder.
set(CPACK_PACKAGE_NAME mcw)
set(CPACK_PACKAGE_VENDOR "The mcw authors")
set(CPACK_PACKAGE_CONTACT "The mcw authors <mcw@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "codec, tool and archiving service for animated mesh caches")
set(CPACK_PACKAGE_DESCRIPTION "mcw compresses the vertex caches of animation pipelines (PC2, MDD, OBJ frames,
glTF animation) with temporal wavelets; mcwd archives the caches dropped into watched folders.")
set(CPACK_RESOURCE_FILE_LICENSE ${PROJECT_SOURCE_DIR}/LICENSE)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
# Install into a staging DESTDIR with the real prefix, so that the unit
# written at install time names /usr/bin/mcwd and the settings go to /etc.
set(CPACK_SET_DESTDIR ON)
set(CPACK_INSTALL_PREFIX /usr)
set(CPACK_GENERATOR DEB)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION utils)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# The OpenCL backend needs an ICD (PoCL on a CPU); the unit needs systemd.
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "pocl-opencl-icd, systemd")
if(MCW_PYTHON_MODULE)
  # The Python module (lib/python3/dist-packages) is built for one Python
  # minor version and takes numpy arrays.
  string(REPLACE "." ";" _py "${MCW_PYTHON_VERSION}")
  list(GET _py 0 _py_major)
  list(GET _py 1 _py_minor)
  math(EXPR _py_next "${_py_minor} + 1")
  string(APPEND CPACK_DEBIAN_PACKAGE_RECOMMENDS
    ", python3 (>= ${MCW_PYTHON_VERSION}), python3 (<< ${_py_major}.${_py_next}), python3-numpy")
endif()
set(CPACK_DEBIAN_PACKAGE_GENERATE_SHLIBS ON)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
  ${CMAKE_CURRENT_SOURCE_DIR}/deb/postinst ${CMAKE_CURRENT_SOURCE_DIR}/deb/conffiles)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
