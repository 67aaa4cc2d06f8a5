// Numbers as text, whatever the process's locale. printf, strtod, std::to_string(double) and
// streams follow the locale (LC_NUMERIC, or a stream's imbued locale), and a host process may set
// one: Python after locale.setlocale(LC_ALL, "de_DE.UTF-8") would have every 0.05 read as 0 and
// written as 0,05. These functions use std::to_chars / std::from_chars, which never look at a
// locale, and give the text the "C" locale would (tests/unit/common_number_test.cpp checks that
// under a non-C LC_NUMERIC).
#pragma once

#include <string>
#include <string_view>

namespace revreplay {

// The shortest text that reads back to exactly v ("0.1", "1e-05", "inf", "nan").
std::string number_shortest(double v);
// As printf("%.*f", digits, v) in the "C" locale (std::to_string(double) is digits = 6).
std::string number_fixed(double v, int digits = 6);
// As printf("%.*g", digits, v) in the "C" locale.
std::string number_general(double v, int digits = 6);

// The whole of `text` as a double, as strtod reads it in the "C" locale: an optional sign,
// decimal or hexadecimal (0x) digits with an optional exponent, inf, infinity, nan. False if
// anything is left over, nothing is there, or the value is out of range (strtod's ERANGE:
// overflow, or an underflow to zero or to a subnormal number). Unlike strtod, leading white
// space is not skipped (the callers trim).
bool parse_real(std::string_view text, double& v);
// The whole of `text` as a decimal integer with an optional sign; false if anything is left
// over or the value does not fit.
bool parse_integer(std::string_view text, long long& v);

}  // namespace revreplay
