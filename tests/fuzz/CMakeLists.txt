# Fuzzing (issue 7). The targets (targets.cpp) are used twice:
# - always: test_fuzz_corpus replays tests/fuzz/corpus/<target>/ (seeds and past findings) under
#   ctest, in the default and the sanitizer builds;
# - with -DPAMCTL_FUZZ=ON and clang (scripts/fuzz.sh does this): pamctl_fuzz, the libFuzzer
#   driver, built with -fsanitize=fuzzer on top of PAMCTL_SANITIZE.
add_library(pamctl_fuzz_targets STATIC targets.cpp)
# A target for another loader adds its library here (e.g. pamctl::estimators for model files).
target_link_libraries(pamctl_fuzz_targets PUBLIC pamctl::core pamctl::board pamctl::estimators
                                                 pamctl::controllers)
pamctl_configure_target(pamctl_fuzz_targets)

pamctl_add_test(test_fuzz_corpus SOURCES test_fuzz_corpus.cpp LIBS pamctl_fuzz_targets)
target_compile_definitions(test_fuzz_corpus PRIVATE
  PAMCTL_FUZZ_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/corpus")

if(PAMCTL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "PAMCTL_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_executable(pamctl_fuzz fuzz_main.cpp)
  target_link_libraries(pamctl_fuzz PRIVATE pamctl_fuzz_targets)
  pamctl_configure_target(pamctl_fuzz)
  target_link_options(pamctl_fuzz PRIVATE -fsanitize=fuzzer)
endif()
