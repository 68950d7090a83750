#pragma once
// UTF-8 validation shared by the core's text writers (rig_log.cpp, provenance.cpp). Private to
// the core: not installed.

#include <cstddef>
#include <string_view>

namespace pamctl::detail {

/// Length of the valid UTF-8 sequence that starts at s[i] (1 for any ASCII byte, control
/// bytes included), or 0 when the bytes there are not valid UTF-8 (a bad lead byte, an
/// overlong form, a surrogate, beyond U+10FFFF, or cut by the end of `s`).
inline std::size_t utf8_sequence_length(std::string_view s, std::size_t i) noexcept {
  const auto c = static_cast<unsigned char>(s[i]);
  if (c < 0x80) return 1;
  std::size_t len = 0;
  unsigned lo = 0x80, hi = 0xbf;  // allowed range of the second byte
  if (c >= 0xc2 && c <= 0xdf) {
    len = 2;
  } else if (c >= 0xe0 && c <= 0xef) {
    len = 3;
    if (c == 0xe0) lo = 0xa0;  // overlong
    if (c == 0xed) hi = 0x9f;  // surrogates
  } else if (c >= 0xf0 && c <= 0xf4) {
    len = 4;
    if (c == 0xf0) lo = 0x90;  // overlong
    if (c == 0xf4) hi = 0x8f;  // beyond U+10FFFF
  } else {
    return 0;
  }
  if (i + len > s.size()) return 0;
  for (std::size_t k = 1; k < len; ++k) {
    const auto b = static_cast<unsigned char>(s[i + k]);
    if (b < (k == 1 ? lo : 0x80u) || b > (k == 1 ? hi : 0xbfu)) return 0;
  }
  return len;
}

}  // namespace pamctl::detail
