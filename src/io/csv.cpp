#include "io/csv.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "common/errors.hpp"
#include "io/integrity.hpp"
#include "model/params.hpp"

namespace revreplay::io {
namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

// A finite number, or an InputError naming file, line and column.
double number(const std::string& field, const std::string& where, const std::string& column) {
  const std::string s = trim(field);
  double v = 0;
  const char* b = s.data();
  const char* e = s.data() + s.size();
  const auto [ptr, ec] = std::from_chars(b, e, v);
  if (s.empty() || ec != std::errc() || ptr != e)
    throw InputError(where + ": column '" + column + "' value '" + shown(s) + "' is not a number");
  if (!std::isfinite(v)) throw InputError(where + ": column '" + column + "' value '" + shown(s) + "' is not finite");
  return v;
}

std::ifstream open(const std::string& path, const char* what) {
  check_input_file(path, std::string(what) + " file");
  std::ifstream f(path);
  if (!f) throw InputError(std::string(what) + " file '" + path + "' cannot be opened");
  return f;
}

}  // namespace

std::vector<sim::TrajectoryRow> read_trajectory(const std::string& path) {
  std::ifstream file = open(path, "trajectory");
  std::ostringstream ss;
  ss << file.rdbuf();
  return parse_trajectory(ss.str(), path);
}

std::vector<double> read_weights(const std::string& path, int n_action, int n_place) {
  std::ifstream file = open(path, "weights");
  std::ostringstream ss;
  ss << file.rdbuf();
  return parse_weights(ss.str(), path, n_action, n_place);
}

std::vector<sim::TrajectoryRow> parse_trajectory(const std::string& text, const std::string& path) {
  check_text_encoding(text, path);
  std::istringstream f(text);
  std::string line;
  int n = 0;
  // Header.
  while (std::getline(f, line)) {
    ++n;
    if (!trim(line).empty()) break;
  }
  if (trim(line).empty()) throw InputError(path + ": empty file (expected header t,x,y,theta,reward)");
  const std::vector<std::string> names = split(line);
  const std::array<const char*, 5> wanted = {"t", "x", "y", "theta", "reward"};
  std::array<int, 5> col{-1, -1, -1, -1, -1};
  int trial_col = -1;
  for (std::size_t c = 0; c < names.size(); ++c) {
    const std::string h = trim(names[c]);
    // `trial` (as `run --record-trajectory` writes it) is read and ignored, once.
    bool known = h == "trial";
    if (known) {
      if (trial_col >= 0) throw InputError(path + ":" + std::to_string(n) + ": column 'trial' appears twice");
      trial_col = int(c);
    }
    for (std::size_t k = 0; k < wanted.size(); ++k)
      if (h == wanted[k]) {
        if (col[k] >= 0) throw InputError(path + ":" + std::to_string(n) + ": column '" + h + "' appears twice");
        col[k] = int(c);
        known = true;
      }
    if (!known)
      throw InputError(path + ":" + std::to_string(n) + ": unknown column '" + shown(h) + "' (expected t,x,y,theta,reward and optionally trial)");
  }
  for (std::size_t k = 0; k < wanted.size(); ++k)
    if (col[k] < 0) throw InputError(path + ":" + std::to_string(n) + ": missing column '" + wanted[k] + "'");

  std::vector<sim::TrajectoryRow> rows;
  while (std::getline(f, line)) {
    ++n;
    if (trim(line).empty()) continue;
    const std::string where = path + ":" + std::to_string(n);
    const std::vector<std::string> v = split(line);
    if (v.size() != names.size())
      throw InputError(where + ": expected " + std::to_string(names.size()) + " fields, found " + std::to_string(v.size()));
    sim::TrajectoryRow r;
    r.t = number(v[col[0]], where, "t");
    r.x = number(v[col[1]], where, "x");
    r.y = number(v[col[2]], where, "y");
    r.theta = number(v[col[3]], where, "theta");
    const double rw = number(v[col[4]], where, "reward");
    if (rw != -1.0 && rw != 0.0 && rw != 1.0)
      throw InputError(where + ": column 'reward' value '" + shown(trim(v[col[4]])) + "' is not one of -1, 0, 1");
    r.reward = int(rw);
    const double two_pi = 2 * std::numbers::pi;
    r.theta = std::fmod(r.theta, two_pi);
    if (r.theta < 0) r.theta += two_pi;
    if (r.theta >= two_pi) r.theta -= two_pi;
    if (!rows.empty() && !(r.t > rows.back().t))
      throw InputError(where + ": t = " + shown(trim(v[col[0]])) + " is not greater than the previous row's t");
    rows.push_back(r);
  }
  if (rows.size() < 2) throw InputError(path + ": needs at least 2 data rows, found " + std::to_string(rows.size()));
  return rows;
}

std::vector<double> parse_weights(const std::string& text, const std::string& path, int n_action, int n_place) {
  check_text_encoding(text, path);
  const int kAction = n_action, kPlace = n_place;
  const std::string shape = std::to_string(kAction) + " rows x " + std::to_string(kPlace) +
                            " columns (action.count x place.grid_n^2, no header)";
  {  // The shape first: a file of another network's size is refused as such.
    std::istringstream f(text);
    std::string line;
    int n = 0, rows = 0, first = 0;
    std::size_t cols = 0;
    while (std::getline(f, line)) {
      ++n;
      if (trim(line).empty()) continue;
      const std::size_t c = split(line).size();
      if (rows == 0) cols = c, first = n;
      else if (c != cols)
        throw InputError(path + ":" + std::to_string(n) + ": " + std::to_string(c) + " values, the first row has " +
                         std::to_string(cols) + " (expected " + shape + ")");
      ++rows;
    }
    const std::string found = "a weights matrix of " + std::to_string(rows) + " rows x " + std::to_string(cols) +
                              " columns, expected " + shape;
    if (rows > 0 && cols != std::size_t(kPlace))  // (at its first row, where the count is wrong)
      throw InputError(path + ":" + std::to_string(first) + ": " + std::to_string(cols) + " values, expected " +
                       std::to_string(kPlace) + ": " + found);
    if (rows != kAction) throw InputError(path + ": " + found);
  }
  std::istringstream f(text);
  std::vector<double> W(std::size_t(kAction) * kPlace);
  std::string line;
  int n = 0, row = 0;
  while (std::getline(f, line)) {
    ++n;
    if (trim(line).empty()) continue;
    const std::string where = path + ":" + std::to_string(n);
    const std::vector<std::string> v = split(line);
    for (int j = 0; j < kPlace; ++j) {
      const double w = number(v[j], where, std::to_string(j + 1));
      if (w < 0) throw InputError(where + ": column " + std::to_string(j + 1) + " value '" + shown(trim(v[j])) + "' is negative");
      W[std::size_t(j) * kAction + row] = w;
    }
    ++row;
  }
  return W;
}

void append_number(std::string& out, double v) {
  char buf[32];
  const auto [p, ec] = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, p);
}

std::string series_header(const std::string& name, int n) {
  std::string h = "t";
  for (int i = 0; i < n; ++i) h += "," + name + "_" + std::to_string(i);
  return h;
}

CsvWriter::CsvWriter(const std::string& path, const std::string& header) : path_(path) {
  f_ = std::fopen((path_ + ".tmp").c_str(), "wb");
  if (!f_) throw std::runtime_error("cannot write '" + path_ + ".tmp': " + std::strerror(errno));
  buf_.reserve(1 << 16);
  buf_ = header;
  buf_ += '\n';
}

CsvWriter::CsvWriter(CsvWriter&& o) noexcept : path_(std::move(o.path_)), f_(o.f_), buf_(std::move(o.buf_)) { o.f_ = nullptr; }

CsvWriter& CsvWriter::operator=(CsvWriter&& o) noexcept {
  if (this != &o) {
    discard();
    path_ = std::move(o.path_);
    f_ = o.f_;
    buf_ = std::move(o.buf_);
    o.f_ = nullptr;
  }
  return *this;
}

CsvWriter::~CsvWriter() { discard(); }

void CsvWriter::flush() {
  if (!f_ || buf_.empty()) return;
  if (std::fwrite(buf_.data(), 1, buf_.size(), f_) != buf_.size())
    throw std::runtime_error("write to '" + path_ + ".tmp' failed: " + std::strerror(errno));
  buf_.clear();
}

void CsvWriter::row(double t, const double* v, int n) {
  append_number(buf_, t);
  for (int i = 0; i < n; ++i) {
    buf_ += ',';
    append_number(buf_, v[i]);
  }
  buf_ += '\n';
  if (buf_.size() > (1 << 16)) flush();
}

void CsvWriter::line(const std::string& text) {
  buf_ += text;
  buf_ += '\n';
  if (buf_.size() > (1 << 16)) flush();
}

void CsvWriter::commit() {
  if (!f_) return;
  flush();
  const bool ok = std::fflush(f_) == 0 && std::fclose(f_) == 0;
  f_ = nullptr;
  if (!ok) throw std::runtime_error("closing '" + path_ + ".tmp' failed: " + std::strerror(errno));
  std::filesystem::rename(path_ + ".tmp", path_);
}

void CsvWriter::discard() {
  if (!f_) return;
  std::fclose(f_);
  f_ = nullptr;
  std::error_code ec;
  std::filesystem::remove(path_ + ".tmp", ec);
}

void write_matrix(const std::string& path, const double* W, int n_action, int n_place) {
  const int kAction = n_action, kPlace = n_place;
  std::string out;
  out.reserve(std::size_t(kAction) * kPlace * 24);
  for (int i = 0; i < kAction; ++i) {
    for (int j = 0; j < kPlace; ++j) {
      if (j) out += ',';
      append_number(out, W[std::size_t(j) * kAction + i]);
    }
    out += '\n';
  }
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw std::runtime_error("cannot write '" + tmp + "': " + std::strerror(errno));
  const bool ok = std::fwrite(out.data(), 1, out.size(), f) == out.size();
  if (std::fclose(f) != 0 || !ok) throw std::runtime_error("write to '" + tmp + "' failed");
  std::filesystem::rename(tmp, path);
}

}  // namespace revreplay::io
