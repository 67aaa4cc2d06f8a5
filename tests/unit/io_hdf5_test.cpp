// io/hdf5.hpp: what H5File writes, read back with the HDF5 C API (values to the bit, shapes,
// types, chunking and filters, attributes); the .tmp protocol; errors that name the file and
// print nothing; empty datasets; no identifiers left open; threads writing files at once.
#include "io/hdf5.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <thread>

#include "test_support.hpp"

using revreplay::io::H5File;
using revreplay::io::Hdf5Error;
using revreplay::test::TempDir;
namespace fs = std::filesystem;

namespace {

// An identifier of the reading side, closed at scope exit.
struct Id {
  hid_t id;
  herr_t (*close)(hid_t);
  Id(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) { EXPECT_GE(id, 0) << "an HDF5 call failed while reading"; }
  ~Id() {
    if (id >= 0) close(id);
  }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  operator hid_t() const { return id; }
};

Id open_file(const std::string& path) { return Id(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose); }

std::vector<hsize_t> dims_of(hid_t file, const std::string& name) {
  Id d(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose);
  Id s(H5Dget_space(d), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(s);
  std::vector<hsize_t> dims(std::size_t(std::max(rank, 0)));
  H5Sget_simple_extent_dims(s, dims.data(), nullptr);
  return dims;
}

template <class T>
std::vector<T> read_all(hid_t file, const std::string& name, hid_t mem_type) {
  Id d(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose);
  Id s(H5Dget_space(d), H5Sclose);
  std::vector<T> v(std::size_t(H5Sget_simple_extent_npoints(s)));
  if (!v.empty()) {
    EXPECT_GE(H5Dread(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), 0);
  }
  return v;
}

std::vector<std::string> read_strings(hid_t file, const std::string& name) {
  Id d(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose);
  Id s(H5Dget_space(d), H5Sclose);
  Id ft(H5Dget_type(d), H5Tclose);
  EXPECT_EQ(H5Tget_class(ft), H5T_STRING);
  EXPECT_GT(H5Tis_variable_str(ft), 0);
  EXPECT_EQ(H5Tget_cset(ft), H5T_CSET_UTF8);
  Id mt(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(mt, H5T_VARIABLE);
  H5Tset_cset(mt, H5T_CSET_UTF8);
  std::vector<char*> p(std::size_t(H5Sget_simple_extent_npoints(s)));
  std::vector<std::string> out;
  if (p.empty()) return out;
  EXPECT_GE(H5Dread(d, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data()), 0);
  for (char* c : p) out.emplace_back(c ? c : "");
  H5Dvlen_reclaim(mt, s, H5P_DEFAULT, p.data());
  return out;
}

std::string string_attr(hid_t file, const std::string& object, const std::string& name) {
  Id a(H5Aopen_by_name(file, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  Id ft(H5Aget_type(a), H5Tclose);
  EXPECT_GT(H5Tis_variable_str(ft), 0);
  EXPECT_EQ(H5Tget_cset(ft), H5T_CSET_UTF8);
  Id mt(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(mt, H5T_VARIABLE);
  H5Tset_cset(mt, H5T_CSET_UTF8);
  char* p = nullptr;
  EXPECT_GE(H5Aread(a, mt, &p), 0);
  std::string v = p ? p : "";
  Id s(H5Screate(H5S_SCALAR), H5Sclose);
  H5Dvlen_reclaim(mt, s, H5P_DEFAULT, &p);
  return v;
}

double double_attr(hid_t file, const std::string& object, const std::string& name) {
  Id a(H5Aopen_by_name(file, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  double v = 0;
  EXPECT_GE(H5Aread(a, H5T_NATIVE_DOUBLE, &v), 0);
  return v;
}

// Layout and filters of a dataset: chunked with shuffle then deflate 4, or contiguous.
void expect_compressed(hid_t file, const std::string& name, bool compressed) {
  Id d(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose);
  Id p(H5Dget_create_plist(d), H5Pclose);
  if (!compressed) {
    EXPECT_EQ(H5Pget_layout(p), H5D_CONTIGUOUS) << name;
    EXPECT_EQ(H5Pget_nfilters(p), 0) << name;
    return;
  }
  EXPECT_EQ(H5Pget_layout(p), H5D_CHUNKED) << name;
  ASSERT_EQ(H5Pget_nfilters(p), 2) << name;
  unsigned flags = 0, cd[4] = {};
  std::size_t ncd = 4;
  char fname[64];
  EXPECT_EQ(H5Pget_filter2(p, 0, &flags, &ncd, cd, sizeof fname, fname, nullptr), H5Z_FILTER_SHUFFLE) << name;
  ncd = 4;
  EXPECT_EQ(H5Pget_filter2(p, 1, &flags, &ncd, cd, sizeof fname, fname, nullptr), H5Z_FILTER_DEFLATE) << name;
  ASSERT_GE(ncd, 1u);
  EXPECT_EQ(cd[0], 4u) << name;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

// Identifiers of files and objects in them that are open anywhere in this process.
ssize_t open_objects() { return H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL); }

std::string bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

}  // namespace

TEST(Hdf5, RoundTripsDoublesIntegersStringsAndAttributes) {
  TempDir tmp;
  const std::string path = tmp.str("a.h5");
  const std::vector<double> m = {0.1, -0.0, 1e-310, std::numeric_limits<double>::max(), 1.0 / 3.0, -2.5,
                                 std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                                 std::numeric_limits<double>::min(), 29.060000000000002, 7, 8};
  const std::vector<double> v = {3.0, 2.0, 1.0};
  const std::vector<std::int32_t> im = {1, -2, 3, std::numeric_limits<std::int32_t>::min(), 5,
                                        std::numeric_limits<std::int32_t>::max()};
  const std::vector<std::string> names = {"reward_on", "", "ψ ỹ — UTF-8", "a,b \"quoted\"\n"};
  {
    H5File f(path);
    f.write("matrix", m.data(), 3, 4);
    f.write("/vector", v.data(), v.size());
    f.write("ints/matrix", im.data(), 2, 3);
    f.write("ints/vector", im.data(), im.size());
    f.write("deep/er/still/x", v.data(), v.size());
    f.write_strings("events/name", names);
    f.attr("manifest", "{\"command\": \"trace\"}");
    f.attr("manifest", "{\"command\": \"replaced\"}");
    f.attr("matrix", "unit", "Hz");
    f.attr("/deep/er", "scale", 0.1);
    f.attr("ints/vector", "offset", -1e-300);
    f.commit();
  }
  ASSERT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  Id file = open_file(path);
  EXPECT_EQ(dims_of(file, "matrix"), (std::vector<hsize_t>{3, 4}));
  EXPECT_TRUE(same_bits(read_all<double>(file, "matrix", H5T_NATIVE_DOUBLE), m));
  EXPECT_EQ(dims_of(file, "vector"), (std::vector<hsize_t>{3}));
  EXPECT_TRUE(same_bits(read_all<double>(file, "vector", H5T_NATIVE_DOUBLE), v));
  EXPECT_EQ(dims_of(file, "ints/matrix"), (std::vector<hsize_t>{2, 3}));
  EXPECT_EQ(read_all<std::int32_t>(file, "ints/matrix", H5T_NATIVE_INT32), im);
  EXPECT_EQ(read_all<std::int32_t>(file, "ints/vector", H5T_NATIVE_INT32), im);
  EXPECT_TRUE(same_bits(read_all<double>(file, "deep/er/still/x", H5T_NATIVE_DOUBLE), v));
  EXPECT_EQ(read_strings(file, "events/name"), names);
  {  // the stored types: little-endian IEEE double, 32-bit signed integer
    Id d(H5Dopen2(file, "matrix", H5P_DEFAULT), H5Dclose);
    Id t(H5Dget_type(d), H5Tclose);
    EXPECT_GT(H5Tequal(t, H5T_IEEE_F64LE), 0);
    Id di(H5Dopen2(file, "ints/matrix", H5P_DEFAULT), H5Dclose);
    Id ti(H5Dget_type(di), H5Tclose);
    EXPECT_GT(H5Tequal(ti, H5T_STD_I32LE), 0);
  }
  for (const char* name : {"matrix", "vector", "ints/matrix", "ints/vector", "deep/er/still/x"})
    expect_compressed(file, name, true);
  EXPECT_EQ(string_attr(file, "/", "manifest"), "{\"command\": \"replaced\"}");
  EXPECT_EQ(string_attr(file, "matrix", "unit"), "Hz");
  EXPECT_EQ(double_attr(file, "deep/er", "scale"), 0.1);
  EXPECT_EQ(double_attr(file, "ints/vector", "offset"), -1e-300);
}

TEST(Hdf5, GrowingDatasetsHoldEveryAppendedRow) {
  TempDir tmp;
  const std::string path = tmp.str("g.h5");
  std::vector<double> t, x;
  {
    H5File f(path);
    f.create_rows("t");
    f.create_rows("x", 100);
    f.create_rows("never", 7);
    for (int k = 0; k < 1000; ++k) {  // across several chunks (327 rows of 100)
      t.push_back(0.01 * k);
      for (int j = 0; j < 100; ++j) x.push_back(std::sin(0.1 * k + j));
      f.append_rows("t", &t.back());
      f.append_rows("x", x.data() + std::size_t(k) * 100);
    }
    std::vector<double> block(700 * 100, 0.5);
    f.append_rows("x", block.data(), 700);
    x.insert(x.end(), block.begin(), block.end());
    EXPECT_EQ(f.rows("x"), 1700u);
    EXPECT_EQ(f.rows("t"), 1000u);
    EXPECT_THROW(f.append_rows("nope", t.data()), Hdf5Error);
    EXPECT_THROW(f.create_rows("t"), Hdf5Error);
    f.commit();
    EXPECT_THROW(f.append_rows("t", t.data()), Hdf5Error);
  }
  Id file = open_file(path);
  EXPECT_EQ(dims_of(file, "t"), (std::vector<hsize_t>{1000}));
  EXPECT_EQ(dims_of(file, "x"), (std::vector<hsize_t>{1700, 100}));
  EXPECT_EQ(dims_of(file, "never"), (std::vector<hsize_t>{0, 7}));
  EXPECT_TRUE(same_bits(read_all<double>(file, "t", H5T_NATIVE_DOUBLE), t));
  EXPECT_TRUE(same_bits(read_all<double>(file, "x", H5T_NATIVE_DOUBLE), x));
  expect_compressed(file, "x", true);
}

TEST(Hdf5, EmptyDatasetsWork) {
  TempDir tmp;
  const std::string path = tmp.str("e.h5");
  {
    H5File f(path);
    f.write("d1", static_cast<const double*>(nullptr), 0);
    f.write("d2", static_cast<const double*>(nullptr), 0, 100);
    f.write("i1", static_cast<const std::int32_t*>(nullptr), 0);
    f.write("i2", static_cast<const std::int32_t*>(nullptr), 0, 3);
    f.write_strings("events/name", {});
    const double none[1] = {0};
    f.write("events/t", none, 0);
    f.commit();
  }
  Id file = open_file(path);
  EXPECT_EQ(dims_of(file, "d1"), (std::vector<hsize_t>{0}));
  EXPECT_EQ(dims_of(file, "d2"), (std::vector<hsize_t>{0, 100}));
  EXPECT_EQ(dims_of(file, "i1"), (std::vector<hsize_t>{0}));
  EXPECT_EQ(dims_of(file, "i2"), (std::vector<hsize_t>{0, 3}));
  EXPECT_EQ(dims_of(file, "events/name"), (std::vector<hsize_t>{0}));
  EXPECT_TRUE(read_all<double>(file, "d2", H5T_NATIVE_DOUBLE).empty());
  EXPECT_TRUE(read_strings(file, "events/name").empty());
  for (const char* name : {"d1", "d2", "i1", "i2", "events/t", "events/name"}) expect_compressed(file, name, false);
}

TEST(Hdf5, WithoutCommitNothingIsLeft) {
  TempDir tmp;
  const std::string path = tmp.str("u.h5");
  const double v[3] = {1, 2, 3};
  {
    H5File f(path);
    f.write("v", v, 3);
    f.create_rows("g", 3);
    f.append_rows("g", v);
    f.attr("manifest", "x");
    EXPECT_TRUE(fs::exists(path + ".tmp"));
    EXPECT_FALSE(fs::exists(path));
  }
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  EXPECT_FALSE(fs::exists(path));
  EXPECT_EQ(open_objects(), 0);
  {  // and after an exception in between
    try {
      H5File f(path);
      f.write("v", v, 3);
      throw std::runtime_error("the run failed");
    } catch (const std::runtime_error&) {
    }
  }
  EXPECT_TRUE(fs::is_empty(tmp.path));
  EXPECT_EQ(open_objects(), 0);
}

TEST(Hdf5, CommitReplacesAnOlderFileAndEndsTheWriter) {
  TempDir tmp;
  const std::string path = tmp.str("c.h5");
  { std::ofstream(path) << "old"; }
  const double v[1] = {4};
  H5File f(path);
  f.write("v", v, 1);
  EXPECT_EQ(bytes(path), "old");  // untouched until commit
  f.commit();
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  EXPECT_NE(bytes(path), "old");
  EXPECT_THROW(f.write("w", v, 1), Hdf5Error);
  EXPECT_THROW(f.attr("a", "b"), Hdf5Error);
  EXPECT_THROW(f.commit(), Hdf5Error);
  Id file = open_file(path);
  EXPECT_TRUE(same_bits(read_all<double>(file, "v", H5T_NATIVE_DOUBLE), {4}));
}

TEST(Hdf5, AnUnwritablePathThrowsNamingItAndPrintsNothing) {
  TempDir tmp;
  { std::ofstream(tmp.str("plain")) << "a file, not a directory"; }
  for (const std::string& path : {std::string("/nonexistent_revreplay_dir/x.h5"), tmp.str("plain/x.h5")}) {
    testing::internal::CaptureStderr();
    try {
      H5File f(path);
      ADD_FAILURE() << "no exception for " << path;
    } catch (const Hdf5Error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(path), std::string::npos) << what;
      EXPECT_NE(what.find("H5Fcreate"), std::string::npos) << what;
    }
    EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
    EXPECT_FALSE(fs::exists(path));
  }
  EXPECT_EQ(open_objects(), 0);
}

TEST(Hdf5, AFailedCallNamesTheObjectAndLeavesTheFileUsable) {
  TempDir tmp;
  const std::string path = tmp.str("f.h5");
  const double v[2] = {1, 2};
  {
    H5File f(path);
    f.write("v", v, 2);
    testing::internal::CaptureStderr();
    try {
      f.write("v", v, 2);  // exists
      ADD_FAILURE() << "no exception";
    } catch (const Hdf5Error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("H5Dcreate2"), std::string::npos) << what;
      EXPECT_NE(what.find(path + ".tmp"), std::string::npos) << what;
      EXPECT_NE(what.find("'v'"), std::string::npos) << what;
    }
    EXPECT_THROW(f.write("v/w", v, 2), Hdf5Error);        // v is a dataset, not a group
    EXPECT_THROW(f.attr("missing", "a", 1.0), Hdf5Error);  // no such object
    EXPECT_THROW(f.write_strings("s", {std::string("a\0b", 3)}), Hdf5Error);
    EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
    f.write("w", v, 2);
    f.commit();
  }
  EXPECT_EQ(open_objects(), 0);
  Id file = open_file(path);
  EXPECT_TRUE(same_bits(read_all<double>(file, "w", H5T_NATIVE_DOUBLE), {1, 2}));
}

TEST(Hdf5, LargeStringAttributes) {
  TempDir tmp;
  const std::string path = tmp.str("l.h5");
  std::string big;
  for (int k = 0; big.size() < (1u << 20); ++k) big += "\"key_" + std::to_string(k) + "\": " + std::to_string(k) + ",\n";
  {
    H5File f(path);
    f.attr("manifest", big);  // larger than the 64 KiB of an attribute in the object header
    f.commit();
  }
  Id file = open_file(path);
  EXPECT_EQ(string_attr(file, "/", "manifest"), big);
}

TEST(Hdf5, TheSameDataGiveTheSameBytes) {
  TempDir tmp;
  const std::vector<double> v = {1, 2, 3, 4, 5, 6};
  auto make = [&](const std::string& path) {
    H5File f(path);
    f.write("a/b", v.data(), 2, 3);
    f.write_strings("a/s", {"x", "y"});
    f.create_rows("g", 3);
    f.append_rows("g", v.data(), 2);
    f.attr("a", "k", "v");
    f.commit();
  };
  make(tmp.str("1.h5"));
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));  // object times have 1 s resolution
  make(tmp.str("2.h5"));
  EXPECT_EQ(bytes(tmp.str("1.h5")), bytes(tmp.str("2.h5")));
}

TEST(Hdf5, ThreadsWriteTheirOwnFilesAtOnce) {
  TempDir tmp;
  constexpr int kThreads = 8, kRows = 2000, kCols = 100;
  auto value = [](int th, int r, int c) { return std::sin(th * 1e5 + r * 100.0 + c) / (1 + th); };
  std::vector<std::string> errors(kThreads);
  std::vector<std::thread> pool;
  for (int th = 0; th < kThreads; ++th)
    pool.emplace_back([&, th] {
      try {
        H5File f(tmp.str("thread_" + std::to_string(th) + ".h5"));
        f.create_rows("rows", kCols);
        std::vector<double> row(kCols);
        for (int r = 0; r < kRows; ++r) {
          for (int c = 0; c < kCols; ++c) row[std::size_t(c)] = value(th, r, c);
          f.append_rows("rows", row.data());
        }
        std::vector<std::int32_t> ints(kRows);
        for (int r = 0; r < kRows; ++r) ints[std::size_t(r)] = th * kRows + r;
        f.write("group/ints", ints.data(), ints.size());
        f.write_strings("group/names", {"thread", std::to_string(th)});
        f.attr("thread", std::to_string(th));
        f.attr("group", "index", double(th));
        if (th % 4 == 3) return;  // not committed: removed
        f.commit();
      } catch (const std::exception& e) {
        errors[std::size_t(th)] = e.what();
      }
    });
  for (auto& t : pool) t.join();
  for (int th = 0; th < kThreads; ++th) EXPECT_EQ(errors[std::size_t(th)], "") << "thread " << th;
  EXPECT_EQ(open_objects(), 0);
  for (int th = 0; th < kThreads; ++th) {
    const std::string path = tmp.str("thread_" + std::to_string(th) + ".h5");
    EXPECT_FALSE(fs::exists(path + ".tmp"));
    if (th % 4 == 3) {
      EXPECT_FALSE(fs::exists(path));
      continue;
    }
    Id file = open_file(path);
    std::vector<double> want;
    for (int r = 0; r < kRows; ++r)
      for (int c = 0; c < kCols; ++c) want.push_back(value(th, r, c));
    EXPECT_TRUE(same_bits(read_all<double>(file, "rows", H5T_NATIVE_DOUBLE), want)) << path;
    const auto ints = read_all<std::int32_t>(file, "group/ints", H5T_NATIVE_INT32);
    ASSERT_EQ(ints.size(), std::size_t(kRows));
    EXPECT_EQ(ints.front(), th * kRows);
    EXPECT_EQ(ints.back(), th * kRows + kRows - 1);
    EXPECT_EQ(read_strings(file, "group/names"), (std::vector<std::string>{"thread", std::to_string(th)}));
    EXPECT_EQ(string_attr(file, "/", "thread"), std::to_string(th));
    EXPECT_EQ(double_attr(file, "group", "index"), double(th));
  }
}
