#include <pamctl/names.hpp>

#include <algorithm>
#include <cctype>

namespace pamctl {
namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

}  // namespace

std::size_t edit_distance(std::string_view a, std::string_view b) {
  // Three rows of the dynamic programme: cur[j] is the distance of a[0, i) to b[0, j).
  std::vector<std::size_t> before(b.size() + 1), prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      cur[j] =
          std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
      // Two neighbours swapped ("fibre" for "fiber") is one slip, not two.
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        cur[j] = std::min(cur[j], before[j - 2] + 1);
    }
    std::swap(before, prev);
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string nearest_name(std::string_view name, const std::vector<std::string>& candidates) {
  const std::string n = lower(name);
  if (n.empty()) return {};
  std::string best;
  std::size_t best_distance = 0;
  for (const std::string& c : candidates) {
    if (c == name) return {};
    const std::string lc = lower(c);
    std::size_t d = edit_distance(n, lc);
    const std::size_t longer = std::max(n.size(), lc.size());
    const std::size_t limit = std::min<std::size_t>(3, std::max<std::size_t>(1, longer / 3));
    // A name cut short ("smooth" for "smooth-random") is a likely slip too.
    const bool prefix =
        n.size() >= 3 && lc.size() <= 2 * n.size() + 1 && lc.compare(0, n.size(), n) == 0;
    if (d > limit && !prefix) continue;
    if (prefix) d = std::min(d, limit);
    if (best.empty() || d < best_distance) {
      best = c;
      best_distance = d;
    }
  }
  return best;
}

std::string did_you_mean(std::string_view name, const std::vector<std::string>& candidates,
                         std::string_view quote) {
  const std::string best = nearest_name(name, candidates);
  if (best.empty()) return {};
  return " (did you mean " + std::string(quote) + best + std::string(quote) + "?)";
}

std::string join_names(const std::vector<std::string>& names, std::string_view last_sep) {
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i > 0) out += i + 1 == names.size() ? std::string(last_sep) : std::string(", ");
    out += names[i];
  }
  return out;
}

std::string csv_separator_hint(std::string_view line) {
  const char* kind = line.find(';') != std::string_view::npos    ? "';'-separated"
                     : line.find('\t') != std::string_view::npos ? "tab-separated"
                                                                 : nullptr;
  if (kind == nullptr) return {};
  return std::string(" (the file looks ") + kind +
         ": rig logs are comma-separated with '.' decimals)";
}

}  // namespace pamctl
