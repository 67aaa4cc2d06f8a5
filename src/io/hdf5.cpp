// HDF5 output through libhdf5's C API (io/hdf5.hpp). Every identifier is owned by a Handle that
// closes it (on success and on every error path), and every call into the library happens with
// the one library mutex held: Handles are created and destroyed only inside a Lock's scope.
#include "io/hdf5.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
#include <utility>

namespace revreplay::io {
namespace {

// Debian's serial libhdf5 is not built to be called from several threads at once.
std::mutex& library_mutex() {
  static std::mutex m;
  return m;
}

// Holds the library mutex, and switches off HDF5's printing of its error stack (per thread in
// a thread-safe build, hence on every acquisition): failures are reported by exceptions.
class Lock {
 public:
  explicit Lock(bool strict = true) : guard_(library_mutex()) {
    if (H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr) < 0 && strict)
      throw Hdf5Error("HDF5 H5Eset_auto2 failed (cannot silence the HDF5 error stack)");
  }

 private:
  std::lock_guard<std::mutex> guard_;
};

// An HDF5 identifier and the function that closes it.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), close_(closer) {}
  Handle(Handle&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = H5I_INVALID_HID; }
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      close_ = o.close_;
      o.id_ = H5I_INVALID_HID;
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() { reset(); }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  // Closes, returning the close function's result (for a checked close); the id is dropped
  // either way.
  herr_t close() {
    if (id_ < 0) return 0;
    const herr_t r = close_(id_);
    id_ = H5I_INVALID_HID;
    return r;
  }
  void reset() noexcept { (void)close(); }

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer close_ = nullptr;
};

// HDF5's own description of the error: the API function's and the most specific one on the
// stack ("unable to create file (unable to open file: name = ..., errno = 2, ...)"); the stack
// is cleared.
herr_t collect_error(unsigned n, const H5E_error2_t* err, void* data) {
  auto* first_last = static_cast<std::pair<std::string, std::string>*>(data);
  const std::string desc = err && err->desc ? err->desc : "";
  if (n == 0) first_last->first = desc;
  first_last->second = desc;
  return 0;
}

std::string hdf5_message() {
  std::pair<std::string, std::string> first_last;
  const bool walked = H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, collect_error, &first_last) >= 0;
  (void)H5Eclear2(H5E_DEFAULT);
  if (!walked) return {};
  const auto& [first, last] = first_last;
  if (first.empty() || first == last) return last;
  return last.empty() ? first : first + " (" + last + ")";
}

// Chunks of about 256 KiB (HDF5's default chunk cache is 1 MiB per dataset).
constexpr std::size_t kChunkBytes = std::size_t(1) << 18;

// A growing dataset: rows are buffered and written a chunk at a time.
struct Series {
  Handle dset;
  std::size_t cols = 0;        // 0: 1-D
  std::size_t width = 1;       // values per row
  std::size_t chunk_rows = 1;
  std::size_t written = 0;     // rows in the file
  std::size_t buffered = 0;    // rows in buf
  std::vector<double> buf;
};

}  // namespace

struct H5File::Impl {
  std::string path, tmp;
  Handle file;
  std::map<std::string, Series> series;
  bool committed = false;

  [[noreturn]] void fail(const char* function, const std::string& object = {}) const {
    std::string what = std::string("HDF5 ") + function + " failed for '" + tmp + "'";
    if (!object.empty()) what += " (object '" + object + "')";
    const std::string detail = hdf5_message();
    if (!detail.empty()) what += ": " + detail;
    throw Hdf5Error(what);
  }
  template <class T>
  T check(T r, const char* function, const std::string& object = {}) const {
    if (r < 0) fail(function, object);
    return r;
  }
  Handle own(hid_t id, Handle::Closer close, const char* function, const std::string& object = {}) const {
    if (id < 0) fail(function, object);
    return Handle(id, close);
  }
  void usable(const std::string& object) const {
    if (committed) throw Hdf5Error("HDF5 file '" + path + "' is already committed (writing '" + object + "')");
    if (!file.valid()) throw Hdf5Error("HDF5 file '" + tmp + "' is closed after an error (writing '" + object + "')");
  }

  // Object-creation properties: no modification times, so the same data give the same bytes.
  Handle dataset_props(int rank, const hsize_t* chunk, const std::string& name) const {
    Handle p = own(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, "H5Pcreate", name);
    check(H5Pset_obj_track_times(p.get(), false), "H5Pset_obj_track_times", name);
    if (chunk) {
      check(H5Pset_chunk(p.get(), rank, chunk), "H5Pset_chunk", name);
      check(H5Pset_shuffle(p.get()), "H5Pset_shuffle", name);
      check(H5Pset_deflate(p.get(), 4), "H5Pset_deflate", name);
    }
    return p;
  }

  // Creates the groups above `name` that do not exist yet.
  void make_parents(const std::string& name) const {
    std::string prefix = name.starts_with('/') ? "/" : "";
    std::size_t start = prefix.size();
    for (std::size_t slash; (slash = name.find('/', start)) != std::string::npos; start = slash + 1) {
      if (slash == start) continue;  // "a//b": HDF5 reads it as "a/b"
      prefix.append(name, start, slash - start);
      if (check(H5Lexists(file.get(), prefix.c_str(), H5P_DEFAULT), "H5Lexists", prefix) == 0) {
        Handle gcpl = own(H5Pcreate(H5P_GROUP_CREATE), H5Pclose, "H5Pcreate", prefix);
        check(H5Pset_obj_track_times(gcpl.get(), false), "H5Pset_obj_track_times", prefix);
        Handle g = own(H5Gcreate2(file.get(), prefix.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT), H5Gclose,
                       "H5Gcreate2", prefix);
        check(g.close(), "H5Gclose", prefix);
      }
      prefix += '/';
    }
  }

  void write_array(const std::string& name, hid_t file_type, hid_t mem_type, std::size_t elem, const void* data,
                   std::size_t rows, std::size_t cols) {
    usable(name);
    const std::size_t width = cols ? cols : 1;
    if (rows > std::numeric_limits<std::size_t>::max() / width / elem)
      throw Hdf5Error("HDF5 dataset '" + name + "' in '" + tmp + "' is too large");
    const int rank = cols ? 2 : 1;
    const hsize_t dims[2] = {hsize_t(rows), hsize_t(cols)};
    const bool chunked = rows * width > 0;
    hsize_t chunk[2] = {0, 0};
    if (chunked) {
      const std::size_t per_chunk = std::max<std::size_t>(1, kChunkBytes / elem);
      if (cols) {
        chunk[1] = std::min(cols, per_chunk);
        chunk[0] = std::clamp<std::size_t>(per_chunk / chunk[1], 1, rows);
      } else {
        chunk[0] = std::min(rows, per_chunk);
      }
    }
    make_parents(name);
    Handle space = own(H5Screate_simple(rank, dims, nullptr), H5Sclose, "H5Screate_simple", name);
    Handle dcpl = dataset_props(rank, chunked ? chunk : nullptr, name);
    Handle dset = own(H5Dcreate2(file.get(), name.c_str(), file_type, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
                      H5Dclose, "H5Dcreate2", name);
    if (rows * width > 0) check(H5Dwrite(dset.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "H5Dwrite", name);
    check(dset.close(), "H5Dclose", name);
  }

  Handle utf8_string_type(const std::string& object) const {
    Handle t = own(H5Tcopy(H5T_C_S1), H5Tclose, "H5Tcopy", object);
    check(H5Tset_size(t.get(), H5T_VARIABLE), "H5Tset_size", object);
    check(H5Tset_cset(t.get(), H5T_CSET_UTF8), "H5Tset_cset", object);
    return t;
  }

  // An attribute `name` of `type` on `object`, replacing one of that name: a scalar, or `n`
  // values (n > 0: a 1-D array).
  void write_attr(const std::string& object, const std::string& name, hid_t file_type, hid_t mem_type,
                  const void* value, std::size_t n = 0) {
    const std::string where = object + " @" + name;
    usable(where);
    Handle obj = own(H5Oopen(file.get(), object.c_str(), H5P_DEFAULT), H5Oclose, "H5Oopen", object);
    if (check(H5Aexists(obj.get(), name.c_str()), "H5Aexists", where) > 0)
      check(H5Adelete(obj.get(), name.c_str()), "H5Adelete", where);
    const hsize_t dims[1] = {hsize_t(n)};
    Handle space = n ? own(H5Screate_simple(1, dims, nullptr), H5Sclose, "H5Screate_simple", where)
                     : own(H5Screate(H5S_SCALAR), H5Sclose, "H5Screate", where);
    Handle a = own(H5Acreate2(obj.get(), name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                   "H5Acreate2", where);
    check(H5Awrite(a.get(), mem_type, value), "H5Awrite", where);
    check(a.close(), "H5Aclose", where);
    check(obj.close(), "H5Oclose", object);
  }

  void flush(const std::string& name, Series& s) {
    if (s.buffered == 0) return;
    const hsize_t extent[2] = {hsize_t(s.written + s.buffered), hsize_t(s.cols)};
    const hsize_t start[2] = {hsize_t(s.written), 0};
    const hsize_t count[2] = {hsize_t(s.buffered), hsize_t(s.cols)};
    const int rank = s.cols ? 2 : 1;
    check(H5Dset_extent(s.dset.get(), extent), "H5Dset_extent", name);
    Handle fspace = own(H5Dget_space(s.dset.get()), H5Sclose, "H5Dget_space", name);
    check(H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start, nullptr, count, nullptr), "H5Sselect_hyperslab", name);
    Handle mspace = own(H5Screate_simple(rank, count, nullptr), H5Sclose, "H5Screate_simple", name);
    check(H5Dwrite(s.dset.get(), H5T_NATIVE_DOUBLE, mspace.get(), fspace.get(), H5P_DEFAULT, s.buf.data()), "H5Dwrite",
          name);
    s.written += s.buffered;
    s.buffered = 0;
  }

  // Closes everything without checking (the error and destructor paths).
  void close_all() noexcept {
    for (auto& [name, s] : series) s.dset.reset();
    file.reset();
  }
};

H5File::H5File(const std::string& path) : impl_(std::make_unique<Impl>()) {
  // HDF5 1.10's H5Fclose can fail on a full disk and still free the file, which then crashes
  // the library's exit handler (HDFGroup/hdf5 HDFFV-11052, fixed in 1.14): the library is not
  // torn down at exit. This must precede every other HDF5 call; if something in this process
  // has started the library already, it changes nothing.
  static const bool no_atexit = [] {
    const std::lock_guard<std::mutex> guard(library_mutex());
    return H5dont_atexit() >= 0;
  }();
  (void)no_atexit;
  impl_->path = path;
  impl_->tmp = path + ".tmp";
  const Lock lock;
  Impl& m = *impl_;
  Handle fcpl = m.own(H5Pcreate(H5P_FILE_CREATE), H5Pclose, "H5Pcreate");
  m.check(H5Pset_obj_track_times(fcpl.get(), false), "H5Pset_obj_track_times");
  Handle fapl = m.own(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "H5Pcreate");
  // H5Fclose fails (rather than leaving the file open) if any object in it is still open.
  m.check(H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_SEMI), "H5Pset_fclose_degree");
#if H5_VERSION_GE(1, 10, 7)
  // The .tmp is this process's alone; file locks fail on some network file systems.
  m.check(H5Pset_file_locking(fapl.get(), false, true), "H5Pset_file_locking");
#endif
  m.file = m.own(H5Fcreate(m.tmp.c_str(), H5F_ACC_TRUNC, fcpl.get(), fapl.get()), H5Fclose, "H5Fcreate");
}

H5File::~H5File() {
  try {
    const Lock lock(false);
    if (impl_) {
      impl_->close_all();
      if (!impl_->committed) {
        std::error_code ec;
        std::filesystem::remove(impl_->tmp, ec);
      }
      impl_.reset();
    }
  } catch (...) {
  }
}

void H5File::write(const std::string& name, const double* data, std::size_t rows, std::size_t cols) {
  const Lock lock;
  impl_->write_array(name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, sizeof(double), data, rows, cols);
}

void H5File::write(const std::string& name, const std::int32_t* data, std::size_t rows, std::size_t cols) {
  const Lock lock;
  impl_->write_array(name, H5T_STD_I32LE, H5T_NATIVE_INT32, sizeof(std::int32_t), data, rows, cols);
}

void H5File::write_strings(const std::string& name, const std::vector<std::string>& values) {
  const Lock lock;
  Impl& m = *impl_;
  m.usable(name);
  std::vector<const char*> ptrs;
  ptrs.reserve(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (values[i].find('\0') != std::string::npos)
      throw Hdf5Error("HDF5 string dataset '" + name + "' in '" + m.tmp + "': value " + std::to_string(i) +
                      " contains a NUL byte");
    ptrs.push_back(values[i].c_str());
  }
  m.make_parents(name);
  Handle type = m.utf8_string_type(name);
  const hsize_t dims[1] = {hsize_t(values.size())};
  Handle space = m.own(H5Screate_simple(1, dims, nullptr), H5Sclose, "H5Screate_simple", name);
  Handle dcpl = m.dataset_props(1, nullptr, name);
  Handle dset = m.own(H5Dcreate2(m.file.get(), name.c_str(), type.get(), space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
                      H5Dclose, "H5Dcreate2", name);
  if (!ptrs.empty()) m.check(H5Dwrite(dset.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()), "H5Dwrite", name);
  m.check(dset.close(), "H5Dclose", name);
}

void H5File::attr(const std::string& name, const std::string& value) { attr("/", name, value); }

void H5File::attr(const std::string& object, const std::string& name, const std::string& value) {
  const Lock lock;
  Impl& m = *impl_;
  if (value.find('\0') != std::string::npos)
    throw Hdf5Error("HDF5 attribute '" + name + "' of '" + object + "' in '" + m.tmp + "' contains a NUL byte");
  Handle type = m.utf8_string_type(object + " @" + name);
  const char* p = value.c_str();
  m.write_attr(object, name, type.get(), type.get(), &p);
}

void H5File::attr(const std::string& object, const std::string& name, double value) {
  const Lock lock;
  impl_->write_attr(object, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value);
}

void H5File::attr_int(const std::string& object, const std::string& name, std::int64_t value) {
  const Lock lock;
  impl_->write_attr(object, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &value);
}

void H5File::attr_doubles(const std::string& object, const std::string& name, const std::vector<double>& values) {
  const Lock lock;
  if (values.empty()) throw Hdf5Error("HDF5 attribute '" + name + "' of '" + object + "' in '" + impl_->tmp + "': no values");
  impl_->write_attr(object, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, values.data(), values.size());
}

void H5File::attr_strings(const std::string& object, const std::string& name, const std::vector<std::string>& values) {
  const Lock lock;
  Impl& m = *impl_;
  std::vector<const char*> ptrs;
  for (const std::string& v : values) {
    if (v.find('\0') != std::string::npos)
      throw Hdf5Error("HDF5 attribute '" + name + "' of '" + object + "' in '" + m.tmp + "' contains a NUL byte");
    ptrs.push_back(v.c_str());
  }
  if (ptrs.empty()) throw Hdf5Error("HDF5 attribute '" + name + "' of '" + object + "' in '" + m.tmp + "': no values");
  Handle type = m.utf8_string_type(object + " @" + name);
  m.write_attr(object, name, type.get(), type.get(), ptrs.data(), ptrs.size());
}

void H5File::create_rows(const std::string& name, std::size_t cols) {
  const Lock lock;
  Impl& m = *impl_;
  m.usable(name);
  if (m.series.count(name)) throw Hdf5Error("HDF5 dataset '" + name + "' in '" + m.tmp + "' is created twice");
  Series s;
  s.cols = cols;
  s.width = cols ? cols : 1;
  const std::size_t per_chunk = kChunkBytes / sizeof(double);
  const int rank = cols ? 2 : 1;
  const hsize_t col_chunk = std::min(s.width, per_chunk);
  s.chunk_rows = std::max<std::size_t>(1, per_chunk / col_chunk);
  const hsize_t dims[2] = {0, hsize_t(cols)};
  const hsize_t maxdims[2] = {H5S_UNLIMITED, hsize_t(cols)};
  const hsize_t chunk[2] = {hsize_t(s.chunk_rows), col_chunk};
  m.make_parents(name);
  Handle space = m.own(H5Screate_simple(rank, dims, maxdims), H5Sclose, "H5Screate_simple", name);
  Handle dcpl = m.dataset_props(rank, chunk, name);
  s.dset = m.own(H5Dcreate2(m.file.get(), name.c_str(), H5T_IEEE_F64LE, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
                 H5Dclose, "H5Dcreate2", name);
  s.buf.resize(s.chunk_rows * s.width);
  m.series.emplace(name, std::move(s));
}

void H5File::append_rows(const std::string& name, const double* data, std::size_t n) {
  Impl& m = *impl_;
  m.usable(name);
  const auto it = m.series.find(name);
  if (it == m.series.end())
    throw Hdf5Error("HDF5 dataset '" + name + "' in '" + m.tmp + "' was not made by create_rows");
  Series& s = it->second;
  while (n > 0) {
    const std::size_t k = std::min(n, s.chunk_rows - s.buffered);
    std::copy(data, data + k * s.width, s.buf.begin() + std::ptrdiff_t(s.buffered * s.width));
    s.buffered += k;
    data += k * s.width;
    n -= k;
    if (s.buffered == s.chunk_rows) {
      const Lock lock;
      m.usable(name);
      m.flush(name, s);
    }
  }
}

std::size_t H5File::rows(const std::string& name) const {
  const auto it = impl_->series.find(name);
  if (it == impl_->series.end())
    throw Hdf5Error("HDF5 dataset '" + name + "' in '" + impl_->tmp + "' was not made by create_rows");
  return it->second.written + it->second.buffered;
}

void H5File::commit() {
  const Lock lock;
  Impl& m = *impl_;
  m.usable("(commit)");
  try {
    for (auto& [name, s] : m.series) {
      m.flush(name, s);
      m.check(s.dset.close(), "H5Dclose", name);
    }
    m.check(m.file.close(), "H5Fclose");
  } catch (...) {
    m.close_all();
    throw;
  }
  std::error_code ec;
  std::filesystem::rename(m.tmp, m.path, ec);
  if (ec) throw Hdf5Error("cannot rename '" + m.tmp + "' to '" + m.path + "': " + ec.message());
  m.committed = true;
}

const std::string& H5File::path() const { return impl_->path; }

}  // namespace revreplay::io
