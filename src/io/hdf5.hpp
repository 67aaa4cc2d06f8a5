// HDF5 output (the C API of libhdf5, serial): one file written as `path.tmp` and renamed to
// `path` by commit(), like every other output (an uncommitted file is removed). Datasets of
// doubles and 32-bit integers (1-D or 2-D row-major, chunked, shuffle + deflate level 4),
// variable-length UTF-8 string datasets, string, string-list, double and integer attributes, and growing datasets for
// recordings of unknown length. Every HDF5 call is checked; a failure throws Hdf5Error (an I/O
// error: exit code 1) naming the HDF5 function, the file and the object, with HDF5's own message
// (its error-stack printing is switched off). libhdf5 is not thread-safe: every call into it,
// from any H5File, is serialised by one mutex, so threads may write their own files at once.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace revreplay::io {

// An HDF5 failure (also: a rename that fails, a string with a NUL byte, a call after commit()).
struct Hdf5Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class H5File {
 public:
  // Creates `path + ".tmp"` (truncating it). Hdf5Error naming the path on failure.
  explicit H5File(const std::string& path);
  // Without commit(): closes and removes the .tmp file (and `path` is never created). Never throws.
  ~H5File();
  H5File(const H5File&) = delete;
  H5File& operator=(const H5File&) = delete;

  // Datasets: cols == 0 -> 1-D [rows]; else 2-D [rows, cols], row-major. Names may contain '/'
  // (intermediate groups are created). Chunked, shuffle + deflate level 4 when rows * cols > 0;
  // an empty dataset is contiguous and `data` may be null. Stored as little-endian IEEE double /
  // 32-bit integer.
  void write(const std::string& name, const double* data, std::size_t rows, std::size_t cols = 0);
  void write(const std::string& name, const std::int32_t* data, std::size_t rows, std::size_t cols = 0);
  // Variable-length UTF-8 strings, 1-D [values.size()] (contiguous). No NUL bytes in a value.
  void write_strings(const std::string& name, const std::vector<std::string>& values);

  // Scalar attributes (replaced if present): a variable-length UTF-8 string on the root group,
  // or on a dataset or group `object` (a path, "/" is the root); a double (IEEE, little-endian).
  void attr(const std::string& name, const std::string& value);
  void attr(const std::string& object, const std::string& name, const std::string& value);
  void attr(const std::string& object, const std::string& name, double value);
  // A 64-bit integer (little-endian); 1-D arrays of doubles and of variable-length UTF-8 strings.
  void attr_int(const std::string& object, const std::string& name, std::int64_t value);
  void attr_doubles(const std::string& object, const std::string& name, const std::vector<double>& values);
  void attr_strings(const std::string& object, const std::string& name, const std::vector<std::string>& values);

  // Growing double datasets: create_rows makes an empty [0] (cols == 0) or [0, cols] dataset
  // (unlimited rows; chunked and compressed like write()); append_rows adds n rows of `cols`
  // values each (buffered a chunk at a time; everything is written by commit()).
  void create_rows(const std::string& name, std::size_t cols = 0);
  void append_rows(const std::string& name, const double* data, std::size_t n = 1);
  // Rows appended so far to a growing dataset.
  std::size_t rows(const std::string& name) const;

  // Writes what is buffered, closes the file and renames .tmp -> path (atomic). Errors throw
  // (and leave the .tmp to the destructor). Every other call after commit() throws.
  void commit();

  const std::string& path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace revreplay::io
