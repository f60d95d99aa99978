// Internal helpers over the HDF5 C API for io/fields.cpp and io/sample_file.cpp only.
// Not a public header: it includes hdf5.h, whose include directories are private to io.
#pragma once

#include <hdf5.h>

#include <algorithm>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/state/error.hpp"

namespace granosim::h5 {

// Owns one HDF5 identifier and closes it with the matching H5?close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  ~Handle() { reset(); }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, -1)), closer_(o.closer_) {}
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = std::exchange(o.id_, -1);
      closer_ = o.closer_;
    }
    return *this;
  }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  // Close now and report whether closing succeeded (a failed close can lose data).
  bool close() {
    if (id_ < 0) return true;
    const herr_t rc = closer_(std::exchange(id_, -1));
    return rc >= 0;
  }
  void reset() {
    if (id_ >= 0) closer_(std::exchange(id_, -1));
  }

 private:
  hid_t id_ = -1;
  Closer closer_ = nullptr;
};

// Silences HDF5's automatic error stack printing for its lifetime (errors are reported as
// UserError messages instead) and restores the previous handler afterwards.
class QuietErrors {
 public:
  QuietErrors() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietErrors() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  QuietErrors(const QuietErrors&) = delete;
  QuietErrors& operator=(const QuietErrors&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

// Error context: the file name, prefixed to every message as "FILE: cannot write X".
struct Context {
  std::string file;
  std::string prefix;  // group path prefixed to attribute names in read messages ("shape/")
  [[noreturn]] void fail_write(const std::string& what) const {
    throw UserError(file + ": cannot write " + what);
  }
  [[noreturn]] void fail_read(const std::string& what) const {
    throw UserError(file + ": " + what);
  }
};

inline Handle check(hid_t id, Handle::Closer closer, const Context& ctx, const std::string& what) {
  if (id < 0) ctx.fail_write(what);
  return Handle(id, closer);
}

inline void check(herr_t rc, const Context& ctx, const std::string& what) {
  if (rc < 0) ctx.fail_write(what);
}

// ---- writing ----

inline Handle create_group(hid_t parent, const std::string& name, const Context& ctx) {
  return check(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
               ctx, "group " + name);
}

inline void attr_string(hid_t obj, const std::string& name, const std::string& v,
                        const Context& ctx);

// Dataset of rank 1 (cols == 0) or 2 (rows × cols) from contiguous memory of mem_type; with
// `units`, a string attribute "units" on it (SI: "m", "m/s", "Pa", "s"; "1" for a
// dimensionless quantity).
inline void write_dataset(hid_t parent, const std::string& name, hid_t file_type, hid_t mem_type,
                          const void* data, std::size_t rows, std::size_t cols, const Context& ctx,
                          const char* units = nullptr) {
  hsize_t dims[2] = {static_cast<hsize_t>(rows), static_cast<hsize_t>(cols)};
  const int rank = cols == 0 ? 1 : 2;
  Handle space =
      check(H5Screate_simple(rank, dims, nullptr), H5Sclose, ctx, "dataspace of " + name);
  Handle ds = check(H5Dcreate2(parent, name.c_str(), file_type, space.get(), H5P_DEFAULT,
                               H5P_DEFAULT, H5P_DEFAULT),
                    H5Dclose, ctx, "dataset " + name);
  if (rows > 0 && (cols > 0 || rank == 1))
    check(H5Dwrite(ds.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), ctx,
          "dataset " + name);
  if (units != nullptr) attr_string(ds.get(), "units", units, ctx);
  if (!ds.close()) ctx.fail_write("dataset " + name);
}

// Every floating-point dataset says its units.
inline void write_doubles(hid_t parent, const std::string& name, const double* data,
                          std::size_t rows, std::size_t cols, const char* units,
                          const Context& ctx) {
  write_dataset(parent, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, data, rows, cols, ctx, units);
}

inline void write_attr(hid_t obj, const std::string& name, hid_t file_type, hid_t mem_type,
                       const void* data, std::size_t count, const Context& ctx) {
  hsize_t dims[1] = {static_cast<hsize_t>(count)};
  Handle space =
      count == 0 ? check(H5Screate(H5S_SCALAR), H5Sclose, ctx, "attribute " + name)
                 : check(H5Screate_simple(1, dims, nullptr), H5Sclose, ctx, "attribute " + name);
  Handle attr =
      check(H5Acreate2(obj, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
            H5Aclose, ctx, "attribute " + name);
  check(H5Awrite(attr.get(), mem_type, data), ctx, "attribute " + name);
  if (!attr.close()) ctx.fail_write("attribute " + name);
}

inline void attr_double(hid_t obj, const std::string& name, double v, const Context& ctx) {
  write_attr(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &v, 0, ctx);
}
inline void attr_int64(hid_t obj, const std::string& name, std::int64_t v, const Context& ctx) {
  write_attr(obj, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &v, 0, ctx);
}
inline void attr_uint64(hid_t obj, const std::string& name, std::uint64_t v, const Context& ctx) {
  write_attr(obj, name, H5T_STD_U64LE, H5T_NATIVE_UINT64, &v, 0, ctx);
}
inline void attr_doubles(hid_t obj, const std::string& name, const double* v, std::size_t n,
                         const Context& ctx) {
  write_attr(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, v, n, ctx);
}

// Variable-length UTF-8 string attribute (h5py reads it as str).
inline void attr_string(hid_t obj, const std::string& name, const std::string& v,
                        const Context& ctx) {
  Handle type = check(H5Tcopy(H5T_C_S1), H5Tclose, ctx, "string type of " + name);
  check(H5Tset_size(type.get(), H5T_VARIABLE), ctx, "string type of " + name);
  check(H5Tset_cset(type.get(), H5T_CSET_UTF8), ctx, "string type of " + name);
  const char* p = v.c_str();
  write_attr(obj, name, type.get(), type.get(), &p, 0, ctx);
}

// File access list: 1.8 object format or later, so attributes larger than 64 KiB (the deck
// text) go to dense storage.
inline Handle file_access(const Context& ctx) {
  Handle fapl = check(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, ctx, "(file access list)");
  check(H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V18, H5F_LIBVER_LATEST), ctx,
        "(library version bounds)");
  return fapl;
}

// ---- reading ----

inline bool exists(hid_t parent, const std::string& name) {
  return H5Lexists(parent, name.c_str(), H5P_DEFAULT) > 0;
}

// Reads a rank-1 (cols == 0) or rank-2 dataset, checking its shape: rows must equal
// expect_rows unless expect_rows < 0. Returns the row count.
template <class T>
std::size_t read_dataset(hid_t parent, const std::string& name, hid_t mem_type, std::vector<T>& out,
                         std::size_t cols, long long expect_rows, const Context& ctx) {
  if (!exists(parent, name)) ctx.fail_read("missing dataset '" + name + "'");
  Handle ds(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!ds.valid()) ctx.fail_read("cannot open dataset '" + name + "'");
  Handle space(H5Dget_space(ds.get()), H5Sclose);
  if (!space.valid()) ctx.fail_read("cannot read dataspace of '" + name + "'");
  const int rank = H5Sget_simple_extent_ndims(space.get());
  // All the dimensions, whatever the rank (for the message when the rank is wrong).
  std::vector<hsize_t> all(static_cast<std::size_t>(std::max(rank, 1)), 0);
  const bool got = rank >= 0 && H5Sget_simple_extent_dims(space.get(), all.data(), nullptr) >= 0;
  hsize_t dims[2] = {all[0], rank >= 2 ? all[1] : 0};
  const int want_rank = cols == 0 ? 1 : 2;
  if (rank != want_rank || !got || (cols != 0 && dims[1] != cols) ||
      (expect_rows >= 0 && dims[0] != static_cast<hsize_t>(expect_rows))) {
    std::string want = (expect_rows >= 0 ? std::to_string(expect_rows) : std::string("N"));
    if (cols != 0) want += "x" + std::to_string(cols);
    std::string found = (rank < 0 || !got) ? std::string("?") : std::string();
    for (int i = 0; got && i < rank && i < 4; ++i)
      found += (i ? "x" : "") +
               std::to_string(static_cast<unsigned long long>(all[static_cast<std::size_t>(i)]));
    if (got && rank > 4) found += "x...";
    if (rank == 0) found = "scalar";
    ctx.fail_read("dataset '" + name + "' has shape " + found + ", expected " + want);
  }
  // A declared size beyond what a sample can be (the decks' 2e8 elements and their beams):
  // a damaged or foreign file, refused before memory is allocated for it.
  constexpr hsize_t kMaxRows = 2000000000;
  if (dims[0] > kMaxRows)
    ctx.fail_read("dataset '" + name + "' declares " +
                  std::to_string(static_cast<unsigned long long>(dims[0])) +
                  " rows, more than the 2e9 a granosim sample can hold");
  // Element class must be compatible (an integer dataset read as double is a format error).
  Handle ftype(H5Dget_type(ds.get()), H5Tclose);
  if (!ftype.valid() || H5Tget_class(ftype.get()) != H5Tget_class(mem_type))
    ctx.fail_read("dataset '" + name + "' has the wrong element type");
  // Floating point narrower than the memory type (float32 for a double): converted, it would
  // no longer match the file's other data bit for bit, and the checks would fail on numbers
  // that print the same.
  if (H5Tget_class(mem_type) == H5T_FLOAT && H5Tget_size(ftype.get()) < H5Tget_size(mem_type))
    ctx.fail_read("dataset '" + name + "' holds " + std::to_string(8 * H5Tget_size(ftype.get())) +
                  "-bit floats, expected " + std::to_string(8 * H5Tget_size(mem_type)) +
                  "-bit (a sample file stores doubles, for a bit-exact round trip)");
  const std::size_t rows = static_cast<std::size_t>(dims[0]);
  out.resize(rows * (cols == 0 ? 1 : cols));
  if (!out.empty() && H5Dread(ds.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    ctx.fail_read("cannot read dataset '" + name + "'");
  return rows;
}

// Reads a numeric attribute of exactly count values (count == 0: scalar or one value).
template <class T>
void read_attr(hid_t obj, const std::string& name, hid_t mem_type, T* out, std::size_t count,
               const Context& ctx) {
  if (H5Aexists(obj, name.c_str()) <= 0)
    ctx.fail_read("missing attribute '" + ctx.prefix + name + "'");
  Handle attr(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose);
  if (!attr.valid()) ctx.fail_read("cannot open attribute '" + name + "'");
  Handle space(H5Aget_space(attr.get()), H5Sclose);
  const hssize_t n = space.valid() ? H5Sget_simple_extent_npoints(space.get()) : -1;
  const hssize_t want = count == 0 ? 1 : static_cast<hssize_t>(count);
  if (n != want)
    ctx.fail_read("attribute '" + ctx.prefix + name + "' has " + std::to_string(n) +
                  " values, expected " + std::to_string(want));
  Handle ftype(H5Aget_type(attr.get()), H5Tclose);
  if (!ftype.valid() || H5Tget_class(ftype.get()) != H5Tget_class(mem_type))
    ctx.fail_read("attribute '" + ctx.prefix + name + "' has the wrong type");
  if (H5Aread(attr.get(), mem_type, out) < 0) ctx.fail_read("cannot read attribute '" + name + "'");
}

// Reads a string attribute, fixed or variable length.
inline std::string read_attr_string(hid_t obj, const std::string& name, const Context& ctx) {
  if (H5Aexists(obj, name.c_str()) <= 0)
    ctx.fail_read("missing attribute '" + ctx.prefix + name + "'");
  Handle attr(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose);
  if (!attr.valid()) ctx.fail_read("cannot open attribute '" + name + "'");
  Handle ftype(H5Aget_type(attr.get()), H5Tclose);
  if (!ftype.valid() || H5Tget_class(ftype.get()) != H5T_STRING)
    ctx.fail_read("attribute '" + ctx.prefix + name + "' is not a string");
  Handle space(H5Aget_space(attr.get()), H5Sclose);
  if (!space.valid() || H5Sget_simple_extent_npoints(space.get()) != 1)
    ctx.fail_read("attribute '" + ctx.prefix + name + "' is not a single string");
  const htri_t vlen = H5Tis_variable_str(ftype.get());
  if (vlen < 0) ctx.fail_read("cannot read attribute '" + name + "'");
  if (vlen > 0) {
    Handle mtype(H5Tcopy(H5T_C_S1), H5Tclose);
    if (!mtype.valid() || H5Tset_size(mtype.get(), H5T_VARIABLE) < 0)
      ctx.fail_read("cannot read attribute '" + name + "'");
    H5Tset_cset(mtype.get(), H5Tget_cset(ftype.get()));
    char* p = nullptr;
    if (H5Aread(attr.get(), mtype.get(), &p) < 0)
      ctx.fail_read("cannot read attribute '" + name + "'");
    std::string s = p ? p : "";
    if (p) H5free_memory(p);
    return s;
  }
  const std::size_t size = H5Tget_size(ftype.get());
  std::vector<char> buf(size + 1, '\0');
  Handle mtype(H5Tcopy(ftype.get()), H5Tclose);
  if (!mtype.valid() || H5Aread(attr.get(), mtype.get(), buf.data()) < 0)
    ctx.fail_read("cannot read attribute '" + name + "'");
  return std::string(buf.data());
}

}  // namespace granosim::h5
