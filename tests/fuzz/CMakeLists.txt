# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# Fuzz targets. Each is built twice:
#  - always, as a replay driver that ctest runs over the target's corpus
#    (tests/fuzz/corpus/NAME, where crashes that were found and fixed stay);
#  - with -DMCW_FUZZ=ON and clang, as a libFuzzer binary (scripts/fuzz).
set(MCW_FUZZ_CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)

function(mcw_fuzz_target name source)
  set(defs ${ARGN})
  if(MCW_FUZZ)
    add_executable(fuzz_${name} ${source})
    target_link_libraries(fuzz_${name} PRIVATE mcw_pipeline mcw_io)
    target_compile_definitions(fuzz_${name} PRIVATE ${defs})
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  else()
    add_executable(fuzz_replay_${name} ${source})
    target_link_libraries(fuzz_replay_${name} PRIVATE mcw_pipeline mcw_io)
    target_compile_definitions(fuzz_replay_${name} PRIVATE MCW_FUZZ_REPLAY ${defs})
    set_target_properties(fuzz_replay_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
    add_test(NAME FuzzReplay.${name} COMMAND fuzz_replay_${name} ${MCW_FUZZ_CORPUS}/${name})
  endif()
endfunction()

mcw_fuzz_target(mcw_decode fuzz_mcw_decode.cc)
mcw_fuzz_target(pc2 fuzz_readers.cc MCW_FUZZ_FORMAT=".pc2")
mcw_fuzz_target(mdd fuzz_readers.cc MCW_FUZZ_FORMAT=".mdd")
mcw_fuzz_target(obj fuzz_readers.cc MCW_FUZZ_FORMAT=".obj")
mcw_fuzz_target(gltf fuzz_readers.cc MCW_FUZZ_FORMAT=".glb")
mcw_fuzz_target(abc fuzz_readers.cc MCW_FUZZ_FORMAT=".abc")
mcw_fuzz_target(roundtrip fuzz_roundtrip.cc)
