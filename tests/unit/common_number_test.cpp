// Numbers as text without the locale (common/number.hpp): the parse and format functions give the
// "C" locale's text and values, and so do the paths built on them (presets, overrides, sweep files,
// parts, trials rows, range messages), under a locale whose decimal point is a comma. A host
// process may set one: Python after locale.setlocale(LC_ALL, "de_DE.UTF-8") (issue 21).
#include <gtest/gtest.h>

#include <cerrno>
#include <clocale>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <locale>
#include <map>
#include <string>
#include <vector>

#include "common/errors.hpp"
#include "common/number.hpp"
#include "experiment/arguments.hpp"
#include "experiment/sweep.hpp"
#include "experiment/trials.hpp"
#include "io/config.hpp"
#include "io/manifest.hpp"
#include "sim/closed_loop.hpp"

using namespace revreplay;

namespace {

// What the C library itself reads, in the "C" locale (the reference for parse_real).
bool strtod_reads(const std::string& text, double& v) {
  errno = 0;
  char* end = nullptr;
  v = std::strtod(text.c_str(), &end);
  return !text.empty() && end == text.c_str() + text.size() && errno != ERANGE;
}

std::string printf_text(const char* format, int digits, double v) {
  char buf[512];
  std::snprintf(buf, sizeof buf, format, digits, v);
  return buf;
}

const std::vector<std::string> kInputs = {
    "0.05", "1", "-2.5", "+1", "1e5", "1E-5", ".5", "5.", "-0", "0x1p3", "0X1.8p-1", "inf", "-infinity", "nan",
    "1e-310", "4.9e-324", "1e-400", "1e400", "2.2250738585072014e-308", "1,5", "1 ", "", "+", "-", "+-1",
    "0x", "0x-1", "1e", "abc", "1.5.2", "0.1e+2", "00012", "1e+308"};

const std::vector<double> kValues = {0.0, -0.0, 0.5, 0.05, 1.0 / 3, 12345.678, -7e-8, 1e22, 6.02214076e23, 120.0,
                                     0.1 + 0.2, 1e-300, 5e-324, 1.7976931348623157e308};

// The name of an installed locale whose decimal point is not '.' ("" if none).
std::string comma_locale() {
  for (const char* name : {"de_DE.UTF-8", "de_DE.utf8", "fr_FR.UTF-8", "nl_NL.UTF-8", "es_ES.UTF-8", "it_IT.UTF-8"}) {
    if (std::setlocale(LC_ALL, name) == nullptr) continue;
    const bool comma = std::strcmp(std::localeconv()->decimal_point, ".") != 0;
    std::setlocale(LC_ALL, "C");
    if (comma) return name;
  }
  return "";
}

// Everything the locale test compares, by name, as text (numbers as their bits or the text
// written), computed in whatever locale is current.
std::map<std::string, std::string> observe() {
  std::map<std::string, std::string> o;
  for (double v : kValues) {
    o["shortest"] += number_shortest(v) + " ";
    o["fixed"] += number_fixed(v) + " ";
    o["general"] += number_general(v, 3) + " ";
  }
  for (const std::string& t : kInputs) {
    double v = 0;
    std::uint64_t bits = 0;
    if (parse_real(t, v)) std::memcpy(&bits, &v, sizeof bits);
    o["parsed"] += parse_real(t, v) ? std::to_string(bits) + " " : "refused ";
  }
  o["reference"] = io::params_json(io::resolve("reference", {}).params);
  o["paper"] = io::params_json(io::resolve("paper", {}).params);
  o["overridden"] = io::params_json(io::resolve("reference", {"learn.tau_e=0.04", "learn.eta = 2.5e-1"}).params);
  const experiment::SweepConfig cfg = experiment::parse_sweep(
      "[sweep]\nexperiments = 2\ntrials = 3\n[set]\nnumerics.dt = 0.005\n[grid]\nlearn.eta = 0.01, 0.1\n", "locale.ini");
  for (const auto& c : cfg.conditions) o["sweep"] += c.name + ":" + io::params_json(c.params) + "\n";
  sim::TrialRecord r;
  r.experiment = 1;
  r.trial = 1;
  r.time_to_goal = 33.21;
  r.random_walk_fraction = 0.9242424242424242;
  r.mean_action_magnitude = 0.4222985446292349;
  r.robot_time = 33.21000000000196;
  r.goal_x = -0.6;
  r.goal_y = 0.3;
  const std::string digest(64, 'a');
  std::vector<sim::TrialRecord> back;
  experiment::parse_part(experiment::part_provenance_line(digest) + "\n" + experiment::trials_header() + "\n" +
                             experiment::trial_line(r) + "\n",
                         "part.csv", 1, 1, digest, back);
  o["part_row"] = experiment::trial_line(back.at(0));
  try {
    experiment::check(experiment::kActivityDtRange, 0.00001, "activity_dt");
  } catch (const InputError& e) {
    o["real_range_message"] = e.what();
  }
  try {
    experiment::check(experiment::kTrialsRange, 0, "trials");
  } catch (const InputError& e) {
    o["range_message"] = e.what();
  }
  return o;
}

}  // namespace

TEST(NumberText, ParsesAsStrtodInTheCLocale) {
  ASSERT_STREQ(std::setlocale(LC_NUMERIC, nullptr), "C");
  for (const std::string& t : kInputs) {
    double ours = 0, libc = 0;
    const bool a = parse_real(t, ours), b = strtod_reads(t, libc);
    EXPECT_EQ(a, b) << "'" << t << "'";
    if (a && b && !std::isnan(libc)) {
      EXPECT_EQ(ours, libc) << "'" << t << "'";
      EXPECT_EQ(std::signbit(ours), std::signbit(libc)) << "'" << t << "'";
    }
  }
  double v = 0;
  EXPECT_TRUE(parse_real("0.05", v) && v == 0.05);
  EXPECT_FALSE(parse_real(" 1", v)) << "leading white space is the caller's to trim (strtod skips it)";
  EXPECT_FALSE(parse_real("1,5", v));
  long long n = 0;
  EXPECT_TRUE(parse_integer("+42", n) && n == 42);
  EXPECT_TRUE(parse_integer("-7", n) && n == -7);
  for (const char* bad : {"", "4.0", "1e3", " 4", "4 ", "99999999999999999999", "+-1", "0x10"}) EXPECT_FALSE(parse_integer(bad, n)) << bad;
}

TEST(NumberText, FormatsAsPrintfInTheCLocale) {
  ASSERT_STREQ(std::setlocale(LC_NUMERIC, nullptr), "C");
  for (double v : kValues) {
    EXPECT_EQ(number_fixed(v), printf_text("%.*f", 6, v)) << v;
    EXPECT_EQ(number_fixed(v, 1), printf_text("%.*f", 1, v)) << v;
    EXPECT_EQ(number_general(v, 3), printf_text("%.*g", 3, v)) << v;
    EXPECT_EQ(number_general(v), printf_text("%.*g", 6, v)) << v;
    double back = 0;
    if (v == 0 || std::fabs(v) >= 2.2250738585072014e-308) {  // (subnormal numbers are refused, as strtod's ERANGE)
      EXPECT_TRUE(parse_real(number_shortest(v), back) && back == v) << number_shortest(v);
    }
  }
  EXPECT_EQ(number_shortest(0.1), "0.1");
  EXPECT_EQ(number_shortest(1e-5), "1e-05");
}

// Under a locale with a decimal comma, set as a host process would (the C library's and C++'s
// global locale), everything reads and writes exactly what it does in the "C" locale.
TEST(LocaleIndependence, ACommaLocaleChangesNoNumber) {
  const std::string name = comma_locale();
  ASSERT_FALSE(name.empty()) << "no installed locale has a decimal comma: on Debian, uncomment de_DE.UTF-8 in "
                                "/etc/locale.gen and run locale-gen (scripts/setup.sh does)";
  const std::map<std::string, std::string> c = observe();
  std::locale::global(std::locale(name));  // also setlocale(LC_ALL, name)
  EXPECT_STRNE(std::localeconv()->decimal_point, ".");
  char probe[32];
  std::snprintf(probe, sizeof probe, "%.2f", 0.5);
  EXPECT_STREQ(probe, "0,50") << "the locale is in force for printf";
  std::map<std::string, std::string> l;
  try {
    l = observe();
  } catch (...) {
    std::locale::global(std::locale::classic());
    throw;
  }
  std::locale::global(std::locale::classic());
  std::setlocale(LC_ALL, "C");
  ASSERT_EQ(l.size(), c.size());
  for (const auto& [what, text] : c) EXPECT_EQ(l.at(what), text) << what;
  EXPECT_EQ(c.at("part_row"), "1,1,33.21,0,0,0.9242424242424242,0.4222985446292349,0,33.21000000000196,0,-0.6,0.3,0");
  EXPECT_EQ(c.at("range_message"), "trials 0 must be in [1, 100000]");
  EXPECT_EQ(c.at("real_range_message"), "activity_dt 0.000010 must be in [0.0001, 60] s");
}
