// The command line of this run of the tool and the provenance every output records
// (docs/rig-log.md "Provenance", docs/model-format.md, docs/plant-format.md).
#include <string>
#include <utility>
#include <vector>

#include "tool.hpp"

namespace pamctl::tool {
namespace {

std::string& invocation_text() {
  static std::string text;
  return text;
}

}  // namespace

void set_invocation(int argc, char** argv) {
  // "pamctl", not argv[0]: the build or install path says nothing a reader can retype.
  std::vector<std::string> words = {"pamctl"};
  for (int i = 1; i < argc; ++i) words.emplace_back(argv[i]);
  invocation_text() = quote_command_line(words);
}

const std::string& invocation() { return invocation_text(); }

Provenance provenance(std::vector<ProvenanceInput> inputs) {
  Provenance p;
  p.pamctl_version = PAMCTL_VERSION;
  p.command = invocation();
  p.inputs = std::move(inputs);
  p.created_utc = utc_now_iso8601();
  return p;
}

}  // namespace pamctl::tool
