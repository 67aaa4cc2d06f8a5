#include "common/number.hpp"

#include <charconv>
#include <cmath>
#include <limits>
#include <system_error>

namespace revreplay {
namespace {

template <class... Format>
std::string to_text(double v, Format... format) {
  // 24 characters hold any shortest or %.17g double; fixed notation of 1e308 needs 309 + digits.
  char buf[400];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, format...);
  if (r.ec != std::errc()) return "?";  // (a precision beyond the buffer: not used here)
  return std::string(buf, r.ptr);
}

}  // namespace

std::string number_shortest(double v) { return to_text(v); }

std::string number_fixed(double v, int digits) { return to_text(v, std::chars_format::fixed, digits); }

std::string number_general(double v, int digits) { return to_text(v, std::chars_format::general, digits); }

bool parse_real(std::string_view text, double& v) {
  bool negative = false;
  if (!text.empty() && (text.front() == '+' || text.front() == '-')) {
    negative = text.front() == '-';
    text.remove_prefix(1);
  }
  if (text.empty() || text.front() == '+' || text.front() == '-') return false;
  std::chars_format format = std::chars_format::general;
  if (text.size() > 2 && text[0] == '0' && (text[1] == 'x' || text[1] == 'X')) {
    format = std::chars_format::hex;
    text.remove_prefix(2);
    if (text.front() == '+' || text.front() == '-') return false;
  }
  double x = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), x, format);
  if (ec != std::errc() || end != text.data() + text.size()) return false;
  // strtod reports ERANGE for a subnormal result too: refused alike.
  if (x != 0 && std::isfinite(x) && std::fabs(x) < std::numeric_limits<double>::min()) return false;
  v = negative ? -x : x;
  return true;
}

bool parse_integer(std::string_view text, long long& v) {
  if (!text.empty() && text.front() == '+') {
    text.remove_prefix(1);
    if (!text.empty() && text.front() == '-') return false;
  }
  if (text.empty() || text.front() == '+') return false;
  long long x = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), x);
  if (ec != std::errc() || end != text.data() + text.size()) return false;
  v = x;
  return true;
}

}  // namespace revreplay
