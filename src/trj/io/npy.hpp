// NumPy .npy arrays and .npz archives (np.save / np.savez / np.savez_compressed).
//
// Supported: little-endian (or byte-order-free) f4 f8 i4 i8 u4 u8 u1 i1 b1,
// fixed-width strings '<U<n>' (UTF-32) and '|S<n>' (bytes), 0-d arrays, C and
// Fortran order, format versions 1.0 2.0 3.0; .npz entries stored or deflated,
// ZIP64 archives, data descriptors. Not supported (rejected with InputError):
// big-endian data, object arrays and pickles ('|O'), structured and sub-array
// dtypes, other dtypes (f2 i2 u2 c8 ...), encrypted or split archives.
// Everything read is checked: a truncated, corrupt or unsupported file throws
// InputError naming the file, the entry and the problem, e.g.
//   motion.npz: entry 'poses': data is 1200 bytes, header says (100, 156) float64 = 124800
// Safe for untrusted input: sizes are checked against the data before any
// allocation, and CRC-32s of .npz entries are verified.
// The ZIP container is read and written by libzip, through zip_archive.hpp
// (private to trj/io); the .npy layer here is trj's own.
// Readers of a known layout (AMASS motions, body models, datasets) go through
// NpzReader: one call per entry checks its presence, dtype, shape and values.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <initializer_list>
#include <map>
#include <string>
#include <vector>

namespace trj {

/// Element type of an array: f4 float32, f8 float64, i1/i4/i8 signed and u1/u4/u8
/// unsigned integers of 1/4/8 bytes, b1 bool (one byte, 0 or 1), unicode '<U<n>'
/// (n UTF-32LE code units), bytes '|S<n>' (n bytes).
enum class DType { f4, f8, i1, i4, i8, u1, u4, u8, b1, unicode, bytes };

/// One array: raw little-endian data in C order (Fortran-order files are
/// transposed on read), with its shape. Strings keep their fixed width.
struct NpyArray {
  DType dtype = DType::f8;
  std::vector<int64_t> shape;   ///< empty for a 0-d array
  int64_t itemsize = 8;         ///< bytes per element (4*n for '<U<n>', n for '|S<n>')
  std::vector<uint8_t> data;    ///< numel() * itemsize bytes, C order

  int64_t numel() const;        ///< product of shape (1 for 0-d)
  int ndim() const { return int(shape.size()); }

  /// All elements converted to double (numeric and bool dtypes; uint64/int64 beyond
  /// 2^53 round). Throws InputError(`where`, ...) for string arrays.
  std::vector<double> toDoubles(const std::string& where = "array") const;
  /// All elements converted to int64. Throws InputError(`where`, ...) for strings,
  /// floats that are not whole numbers (or NaN/inf) and uint64 values above 2^63-1.
  /// uint32 4294967295 (a root's parent in some kintree_tables) stays 4294967295.
  std::vector<int64_t> toInt64(const std::string& where = "array") const;
  /// A 0-d or 1-element string array as UTF-8 (trailing NULs dropped; '|S' bytes are
  /// returned as they are). Throws InputError(`where`, ...) for other arrays and for
  /// '<U' code points that are not Unicode scalar values.
  std::string toString(const std::string& where = "array") const;
  /// A 2-d numeric array (rows by cols) as a row-major double matrix. Throws
  /// InputError(`where`, ...) if not 2-d or not numeric.
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> toMatrix(
      const std::string& where = "array") const;

  /// An array of any numeric dtype from `v` (C order, product(shape) values).
  /// Floats narrow to f4 as C++ does; integer and bool dtypes need whole numbers in
  /// range (bool: nonzero is true). Throws InputError("array", ...) for a value the
  /// dtype cannot hold; RuntimeFailure if `v` does not match `shape` or `dtype` is
  /// a string type.
  static NpyArray fromDoubles(const std::vector<double>& v, std::vector<int64_t> shape,
                              DType dtype = DType::f8);
  /// Same for integers; any numeric dtype (f4/f8 round beyond 2^24/2^53). Throws
  /// InputError("array", ...) for a value out of the dtype's range.
  static NpyArray fromInt64(const std::vector<int64_t>& v, std::vector<int64_t> shape,
                            DType dtype = DType::i8);
  /// A 0-d string array; `unicode` true writes '<U<n>' (n code points; `s` must be
  /// UTF-8, else InputError), false '|S<n>' (n bytes). n is at least 1, as in numpy.
  static NpyArray fromString(const std::string& s, bool unicode = true);
  /// A rows by cols array from any Eigen matrix (see fromDoubles for `dtype`).
  template <typename Derived>
  static NpyArray fromMatrix(const Eigen::MatrixBase<Derived>& m, DType dtype = DType::f8) {
    std::vector<double> v(size_t(m.rows() * m.cols()));
    for (Eigen::Index i = 0; i < m.rows(); ++i)
      for (Eigen::Index j = 0; j < m.cols(); ++j) v[size_t(i * m.cols() + j)] = double(m(i, j));
    return fromDoubles(v, {int64_t(m.rows()), int64_t(m.cols())}, dtype);
  }
};

/// Parse one .npy blob (magic, header dict, data); `where` names it in errors
/// ("file.npz: entry 'poses'"). Header keys may come in any order, with any
/// padding; shapes like '()', '(16,)', '(6890, 3)' (Python 2 '3L' too). Fortran-order
/// data is transposed to C order. Throws InputError for an empty or truncated blob,
/// bad magic, an unknown format version, a malformed header, an unsupported dtype,
/// or data whose size differs from shape x itemsize.
NpyArray parseNpy(const std::string& bytes, const std::string& where);
/// Serialise to .npy the way numpy 1.23+ does: format 1.0 (2.0 when the header needs
/// it), keys sorted, header padded with spaces to a multiple of 64 bytes and ended
/// by '\n', C order. `a` must be consistent (data.size() == numel() * itemsize and
/// itemsize fitting dtype), else RuntimeFailure (an internal error).
std::string serializeNpy(const NpyArray& a);

/// Read a .npy file. Throws InputError(path, ...) for a missing or unreadable file
/// and for everything parseNpy rejects.
NpyArray readNpy(const std::string& path);
/// Atomic write (temporary file, then rename) of serializeNpy(a). Throws
/// RuntimeFailure if the file cannot be written.
void writeNpy(const std::string& path, const NpyArray& a);

/// The entries of an .npz archive by name, without the ".npy" suffix.
using NpzArchive = std::map<std::string, NpyArray>;

/// Read every "<name>.npy" member (other members, folders and "__MACOSX/" entries
/// are skipped, though their records are checked too). Throws InputError naming the file (and
/// the entry where one is at fault) on a missing or empty file, a file that is not a
/// zip, a truncated or corrupt archive (records that disagree: libzip's consistency
/// checks), a truncated or corrupt entry (CRC mismatch, bad deflate data, sizes the
/// file cannot back), an entry name given twice, or an entry that is not a valid .npy
/// (see parseNpy). As in numpy, a deflate stream that ends without its end marker is
/// accepted when its size and CRC-32 match. RuntimeFailure if memory runs out.
NpzArchive readNpz(const std::string& path);
/// readNpz on an archive already in memory; `where` names it in errors.
NpzArchive parseNpz(const std::string& bytes, const std::string& where);
/// Write an archive atomically (temporary file, then rename), one "<name>.npy" member
/// per entry in name order, readable by np.load. `compress` deflates entries (zlib
/// level 6, as np.savez_compressed); `zip64` gives every local header a ZIP64 extra
/// field, as numpy's savez does (zipfile's force_zip64); ZIP64 is used anyway where
/// sizes or offsets need it. Entry names must be non-empty UTF-8. Throws
/// RuntimeFailure if the file cannot be written.
void writeNpz(const std::string& path, const NpzArchive& entries, bool compress = false,
              bool zip64 = false);

/// Entry `name` of `a`, or InputError("<path>: missing entry 'name' (the archive has: ...)").
const NpyArray& npzEntry(const NpzArchive& a, const std::string& name, const std::string& path);

/// The shapes an .npz entry may have: one shape, {N, 3}, or alternatives,
/// {{NpzReader::kAny, 156}, {NpzReader::kAny, 165}}. Each holds one size per
/// dimension; NpzReader::kAny accepts any size (0 too) in that dimension.
class NpzShapes {
 public:
  NpzShapes(std::initializer_list<int64_t> shape) : alternatives_{std::vector<int64_t>(shape)} {}
  NpzShapes(std::initializer_list<std::initializer_list<int64_t>> alternatives);
  /// Whether `shape` is one of the alternatives.
  bool accepts(const std::vector<int64_t>& shape) const;
  /// "(any, 3)", "(any, 156) or (any, 165)".
  std::string describe() const;
  const std::vector<std::vector<int64_t>>& alternatives() const { return alternatives_; }

 private:
  std::vector<std::vector<int64_t>> alternatives_;
};

/// Typed access to the entries of one .npz file, for readers of a known layout: each
/// call finds an entry, checks its dtype, shape and values, and converts it, e.g.
///   const NpzReader npz(path);
///   RowMatrix trans = npz.matrix("trans", {N, 3});
/// Every error is an InputError naming the file and the entry, with what was found
/// and what was expected:
///   motion.npz: missing entry 'trans' (the archive has: betas, poses)
///   motion.npz: entry 'trans': has shape (4, 2), expected (4, 3)
///   motion.npz: entry 'poses': has dtype <U5, expected numbers
///   motion.npz: entry 'poses': contains a non-finite value (nan at [0, 17])
/// `expected`, where a call takes it, replaces the generated description of the
/// shapes in the shape message ("(N,156) SMPL-H or (N,165) SMPL-X axis-angle").
/// Conversions: number reads (matrix, doubles, floats, number) accept float and
/// integer dtypes (integers beyond 2^53 round), integer reads accept integer dtypes
/// and floats holding whole numbers; bool and string entries are refused by both.
class NpzReader {
 public:
  static constexpr int64_t kAny = -1;  ///< any size, in an NpzShapes dimension
  using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

  /// Reads `path` with readNpz (and throws what it throws).
  explicit NpzReader(const std::string& path);
  /// The entries of an archive already read; `path` names it in errors.
  NpzReader(NpzArchive entries, std::string path);

  const std::string& path() const { return path_; }
  const NpzArchive& entries() const { return entries_; }
  bool has(const std::string& name) const { return entries_.count(name) != 0; }
  /// "<path>: entry '<name>'", the `where` of the errors about entry `name`.
  std::string where(const std::string& name) const;

  /// Entry `name`, unchecked. Throws InputError if it is missing (listing the entries).
  const NpyArray& entry(const std::string& name) const;
  /// Entry `name` with one of the `shapes`, any dtype. Throws InputError if it is
  /// missing or has another shape.
  const NpyArray& entry(const std::string& name, const NpzShapes& shapes, const std::string& expected = "") const;

  /// A numeric entry of one of the `shapes` (each at least 2-d) with finite values, as a
  /// matrix with the last dimension as columns and the others flattened into rows, C
  /// order: (V,3,K) gives a (3V) x K matrix whose row 3v + c is coordinate c of vertex v.
  RowMatrix matrix(const std::string& name, const NpzShapes& shapes, const std::string& expected = "") const;
  /// A numeric entry of one of the `shapes` with finite values, all elements in C order.
  std::vector<double> doubles(const std::string& name, const NpzShapes& shapes,
                              const std::string& expected = "") const;
  /// The same as doubles() rounded to float; a value beyond float's range is refused
  /// as non-finite.
  std::vector<float> floats(const std::string& name, const NpzShapes& shapes, const std::string& expected = "") const;
  /// An entry of one of the `shapes` holding whole numbers (integer dtypes, or floats
  /// without a fraction; uint64 values must fit int64), all elements in C order.
  std::vector<int64_t> integers(const std::string& name, const NpzShapes& shapes,
                                const std::string& expected = "") const;
  /// A numeric entry holding exactly one finite value, of any shape: (), (1,), (1, 1).
  double number(const std::string& name) const;
  /// A string entry ('<U' or '|S') holding one string, as UTF-8 (NpyArray::toString).
  std::string text(const std::string& name) const;

 private:
  /// `e` (entry `name`), after checking it holds numbers.
  const NpyArray& numeric(const NpyArray& e, const std::string& name) const;

  NpzArchive entries_;
  std::string path_;
};

/// numpy's name of an element type: "float64", "int32", "bool"; strings as their
/// descriptor, "<U6" or "|S6" (`itemsize` gives the width).
std::string dtypeName(DType dtype, int64_t itemsize);
/// A shape as Python prints it: "()", "(16,)", "(6890, 3)".
std::string shapeString(const std::vector<int64_t>& shape);
/// One-line summary for messages and `trj info`: "float64 (6890, 3)", "<U6 ()".
std::string describe(const NpyArray& a);

}  // namespace trj
