// printable(): escaping of control characters for messages and echoes (see error.hpp).
#include "propdune/core/error.hpp"

#include <fmt/format.h>

namespace propdune {

std::string printable(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  const auto escape = [&](unsigned char b) { out += fmt::format("\\x{:02x}", b); };
  for (std::size_t i = 0; i < text.size();) {
    const auto b = static_cast<unsigned char>(text[i]);
    if (b < 0x20 || b == 0x7f) { // C0 controls (ESC, NUL, CR, LF, ...) and DEL
      escape(b);
      ++i;
      continue;
    }
    if (b < 0x80) {
      out += static_cast<char>(b);
      ++i;
      continue;
    }
    // UTF-8: keep a well-formed sequence unless it encodes a C1 control (U+0080..U+009F, which
    // some terminals read as CSI); escape any other byte.
    const std::size_t len = b >= 0xf0 && b <= 0xf4 ? 4 : b >= 0xe0 ? 3 : b >= 0xc2 && b < 0xe0 ? 2 : 0;
    bool ok = len > 0 && i + len <= text.size() && b < 0xf5;
    for (std::size_t k = 1; ok && k < len; ++k) ok = (static_cast<unsigned char>(text[i + k]) & 0xc0) == 0x80;
    if (ok && len == 2 && b == 0xc2 && static_cast<unsigned char>(text[i + 1]) < 0xa0) ok = false;
    if (ok && len == 3) { // no overlong forms, no UTF-16 surrogates
      const auto b1 = static_cast<unsigned char>(text[i + 1]);
      ok = !(b == 0xe0 && b1 < 0xa0) && !(b == 0xed && b1 >= 0xa0);
    }
    if (ok && len == 4) {
      const auto b1 = static_cast<unsigned char>(text[i + 1]);
      ok = !(b == 0xf0 && b1 < 0x90) && !(b == 0xf4 && b1 >= 0x90);
    }
    if (!ok) {
      escape(b);
      ++i;
      continue;
    }
    // Bidirectional overrides and isolates (U+202A..U+202E, U+2066..U+2069) reorder what the
    // terminal shows ("Trojan Source"): written as \u{....}.
    if (len == 3 && b == 0xe2) {
      const auto b1 = static_cast<unsigned char>(text[i + 1]), b2 = static_cast<unsigned char>(text[i + 2]);
      if ((b1 == 0x80 && b2 >= 0xaa && b2 <= 0xae) || (b1 == 0x81 && b2 >= 0xa6 && b2 <= 0xa9)) {
        out += fmt::format("\\u{{{:04x}}}", (0x2 << 12) | ((b1 & 0x3f) << 6) | (b2 & 0x3f));
        i += 3;
        continue;
      }
    }
    out.append(text.substr(i, len));
    i += len;
  }
  return out;
}

} // namespace propdune
