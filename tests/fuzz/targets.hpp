#pragma once
/// @file
/// The fuzz targets: each feeds untrusted bytes to one of pamctl's loaders. A pamctl::Error of
/// the documented kind is the expected answer to bad input; anything else — another exception
/// (including FuzzFinding, thrown when an invariant breaks), a crash, a sanitizer report, a hang
/// — is a finding. Used by the libFuzzer driver (fuzz_main.cpp, scripts/fuzz.sh) and by
/// test_fuzz_corpus, which replays tests/fuzz/corpus/<name>/ under ctest.

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace pamctl::fuzz {

/// Thrown by a target when the loader accepted or refused an input in a way it must not.
struct FuzzFinding : std::logic_error {
  using std::logic_error::logic_error;
};

/// One target: its name (also the folder of its seed corpus) and the function that runs it.
struct FuzzTarget {
  const char* name;
  void (*run)(const std::string& bytes);
};

/// Every target, in the order scripts/fuzz.sh runs them.
const std::vector<FuzzTarget>& targets();

/// Calls `load(path)` with a path under which `bytes` can be read as a file (an in-memory file,
/// no disk), for loaders that take a path.
void with_file(const std::string& bytes, const std::function<void(const std::string&)>& load);

}  // namespace pamctl::fuzz
