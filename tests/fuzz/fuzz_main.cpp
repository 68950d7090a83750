// The libFuzzer driver (built only with -DPAMCTL_FUZZ=ON and clang; see scripts/fuzz.sh).
// PAMCTL_FUZZ_TARGET=<name> selects the target; PAMCTL_FUZZ_LIST=1 prints the names and exits.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "targets.hpp"

namespace {
const pamctl::fuzz::FuzzTarget* g_target = nullptr;
}

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  if (std::getenv("PAMCTL_FUZZ_LIST") != nullptr) {
    for (const auto& t : pamctl::fuzz::targets()) std::printf("%s\n", t.name);
    std::exit(0);
  }
  const char* name = std::getenv("PAMCTL_FUZZ_TARGET");
  for (const auto& t : pamctl::fuzz::targets())
    if (name != nullptr && std::strcmp(name, t.name) == 0) g_target = &t;
  if (g_target == nullptr) {
    std::fprintf(stderr, "set PAMCTL_FUZZ_TARGET to one of:");
    for (const auto& t : pamctl::fuzz::targets()) std::fprintf(stderr, " %s", t.name);
    std::fprintf(stderr, "\n");
    std::exit(2);
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // An exception escaping here (a FuzzFinding or any unexpected type) ends in std::terminate,
  // which libFuzzer reports as a crash with the input saved.
  g_target->run(std::string(reinterpret_cast<const char*>(data), size));
  return 0;
}
