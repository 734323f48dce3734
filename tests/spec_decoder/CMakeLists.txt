# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
# A second .mcw decoder written from docs/format.md alone (standard library
# only, no project includes), checked against the golden files' checksums.
add_executable(spec_decoder spec_decoder.cc)
target_compile_features(spec_decoder PRIVATE cxx_std_20)
# Section 1.3 of the spec: no fused multiply-add in the float conversion
# (the project sets it globally too; repeated here so the target stands alone).
target_compile_options(spec_decoder PRIVATE -ffp-contract=off)
add_test(NAME spec_decoder.golden
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_golden.sh $<TARGET_FILE:spec_decoder> ${PROJECT_SOURCE_DIR}/tests/golden)
set_tests_properties(spec_decoder.golden PROPERTIES TIMEOUT 300)
# Mutations of the golden files (flipped bytes with the CRC made right,
# bytes and chunks between chunks, retyped chunks, HEAD/GOF/INDX/META fields
# out of range, over-long varints): the spec decoder and `mcw decode` must
# agree on accepting or refusing each, and decode the accepted ones alike.
add_test(NAME spec_decoder.mutations
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mutations.py $<TARGET_FILE:mcw> $<TARGET_FILE:spec_decoder>
          ${PROJECT_SOURCE_DIR}/tests/golden)
set_tests_properties(spec_decoder.mutations PROPERTIES TIMEOUT 300)
