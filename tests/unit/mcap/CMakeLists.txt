# The MCAP library (common/mcap): writer/reader round trips, chunking, truncation, summary
# consistency, write failures, the generated schemas.
skyarm_add_test(mcap_test SOURCES mcap_test.cpp
  LIBS skyarm_mcap skyarm_mcap_schemas LABELS unit TIMEOUT 120)

# Fuzz under AddressSanitizer + UBSan: this executable compiles its own instrumented copy of
# the MCAP reader/writer, info and (DDS builds) export sources instead of linking the
# libraries, so only this test is instrumented. Fast DDS, fastcdr and zstd stay uninstrumented.
set(fuzz_sources mcap_fuzz_test.cpp ${SKYARM_MCAP_SOURCES} ${SKYARM_MCAP_INFO_SOURCES})
set(fuzz_libs skyarm_mcap_schemas ${SKYARM_MCAP_LIBS})
if(SKYARM_WITH_DDS)
  list(APPEND fuzz_sources ${SKYARM_MCAP_EXPORT_SOURCES})
  list(APPEND fuzz_libs skyarm_msgs skyarm_mcap_fill)
endif()
skyarm_add_test(mcap_fuzz_test SOURCES ${fuzz_sources} LIBS ${fuzz_libs} LABELS unit TIMEOUT 300)
target_compile_options(mcap_fuzz_test PRIVATE
  -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all -O1 -g)
target_link_options(mcap_fuzz_test PRIVATE -fsanitize=address,undefined)
if(SKYARM_WITH_DDS)
  target_compile_definitions(mcap_fuzz_test PRIVATE SKYARM_MCAP_FUZZ_WITH_EXPORT=1)
  add_dependencies(mcap_fuzz_test skyarm_mcap_export)  # generates skyarm_export.cpp
endif()

# `skyarm info` / `skyarm export` through the real binary (export needs the DDS types).
if(SKYARM_WITH_DDS)
  skyarm_add_test(mcap_cli_test SOURCES mcap_cli_test.cpp LABELS unit TIMEOUT 120)
  add_dependencies(mcap_cli_test skyarm mcap_interop_fixture)
endif()
