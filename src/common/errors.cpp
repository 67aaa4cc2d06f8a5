#include "common/errors.hpp"

#include <cstdio>

namespace revreplay {

std::string shown(const std::string& value, std::size_t max) {
  std::string out;
  const std::size_t n = value.size();
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char c = static_cast<unsigned char>(value[i]);
    if (out.size() >= max) {
      out += "... (" + std::to_string(n) + " bytes)";
      return out;
    }
    if (c == '\t') out += "\\t";
    else if (c == '\r') out += "\\r";
    else if (c == '\n') out += "\\n";
    else if (c == 0xEF && i + 2 < n && static_cast<unsigned char>(value[i + 1]) == 0xBB &&
             static_cast<unsigned char>(value[i + 2]) == 0xBF) {
      out += "\\uFEFF";  // a byte-order mark
      i += 2;
    } else if (c == 0xC2 && i + 1 < n && static_cast<unsigned char>(value[i + 1]) == 0xA0) {
      out += "\\u00A0";  // a non-breaking space
      i += 1;
    } else if (c < 0x20 || c == 0x7F) {
      char b[8];
      std::snprintf(b, sizeof b, "\\x%02X", c);
      out += b;
    } else {
      out += char(c);
    }
  }
  return out;
}

}  // namespace revreplay
