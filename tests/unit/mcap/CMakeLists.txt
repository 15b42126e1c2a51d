nsteer_add_test(mcap_test SOURCES writer_reader_test.cpp truncation_test.cpp DEPS nsteer::mcap LABELS unit recording)

# The corruption test runs under AddressSanitizer (and UBSan) in every build: it compiles its
# own copy of the library with the sanitizers, so an out-of-bounds read on a broken file fails
# `make test`, not only a sanitizer build.
find_package(zstd REQUIRED CONFIG)
get_target_property(mcap_sources nsteer_mcap SOURCES)
get_target_property(mcap_dir nsteer_mcap SOURCE_DIR)
list(TRANSFORM mcap_sources PREPEND ${mcap_dir}/)
add_library(nsteer_mcap_asan STATIC ${mcap_sources})
target_include_directories(nsteer_mcap_asan PUBLIC ${mcap_dir}/include)
target_link_libraries(nsteer_mcap_asan PRIVATE zstd::libzstd_shared)
# -O1 after the build type's -O3: the sanitized copy only has to find bad reads, and at -O3
# it was the slowest library of the build to compile.
set(asan_flags -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -O1)
target_compile_options(nsteer_mcap_asan PRIVATE ${NSTEER_WARNINGS} ${asan_flags})
target_link_options(nsteer_mcap_asan PUBLIC -fsanitize=address,undefined)
nsteer_add_test(mcap_corruption_asan_test SOURCES corruption_test.cpp DEPS nsteer_mcap_asan LABELS unit recording)
target_compile_options(mcap_corruption_asan_test PRIVATE ${asan_flags})
# Its own flags (sanitizers, -O1): the tests' shared precompiled header does not fit it.
set_target_properties(mcap_corruption_asan_test PROPERTIES DISABLE_PRECOMPILE_HEADERS ON)
set_property(TEST mcap_corruption_asan_test APPEND PROPERTY ENVIRONMENT
             "ASAN_OPTIONS=detect_leaks=1:abort_on_error=1;UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1")
