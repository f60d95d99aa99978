// Sample shapes (DESIGN.md 3.1): a box spanning [0, size], or a cylinder of axis x from
// x = 0 to length, centred on y = z = 0.
#include <unistd.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>

#include "core/sample/cell_grid.hpp"
#include "core/sample/sample.hpp"
#include "core/state/error.hpp"

namespace granosim {

double ShapeSpec::volume() const {
  if (kind == ShapeKind::box) return size.x() * size.y() * size.z();
  return std::numbers::pi * radius * radius * length;
}

Vec3 ShapeSpec::lower() const {
  if (kind == ShapeKind::box) return Vec3::Zero();
  return {0.0, -radius, -radius};
}

Vec3 ShapeSpec::upper() const {
  if (kind == ShapeKind::box) return size;
  return {length, radius, radius};
}

bool ShapeSpec::contains(const Vec3& p, double margin) const {
  if (kind == ShapeKind::box) {
    for (int a = 0; a < 3; ++a)
      if (!(p[a] >= margin && p[a] <= size[a] - margin)) return false;
    return true;
  }
  if (!(p.x() >= margin && p.x() <= length - margin)) return false;
  const double rho = radius - margin;
  return rho >= 0.0 && p.y() * p.y() + p.z() * p.z() <= rho * rho;
}

namespace detail {

std::string format_vec(const Vec3& v) {
  std::ostringstream os;
  os.precision(6);
  os << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
  return os.str();
}

void check_memory_for(double count, const std::string& key) {
  constexpr double kBytesPerElement = 1024.0;
  const double pages = static_cast<double>(sysconf(_SC_PHYS_PAGES));
  const double page = static_cast<double>(sysconf(_SC_PAGE_SIZE));
  if (!(pages > 0.0 && page > 0.0)) return;  // unknown: let the allocation decide
  const double have = pages * page, need = count * kBytesPerElement;
  if (need <= have) return;
  std::ostringstream os;
  os.precision(3);
  os << key << ": " << count << " elements need at least " << need / 1e9
     << " GB of memory (1 kB each at the least), this machine has " << have / 1e9 << " GB";
  throw UserError(os.str());
}

double shape_min_extent(const ShapeSpec& shape) {
  if (shape.kind == ShapeKind::box) return shape.size.minCoeff();
  return std::min(2.0 * shape.radius, shape.length);
}

}  // namespace detail

void validate_shape(const ShapeSpec& shape) {
  std::ostringstream os;
  os.precision(6);
  if (shape.kind == ShapeKind::box) {
    if (!(shape.size.minCoeff() > 0.0) || !shape.size.allFinite())
      throw UserError("sample.size: box edge lengths must be positive, found " +
                      detail::format_vec(shape.size));
  } else {
    if (!(shape.radius > 0.0) || !std::isfinite(shape.radius)) {
      os << "sample.radius: cylinder radius must be positive, found " << shape.radius;
      throw UserError(os.str());
    }
    if (!(shape.length > 0.0) || !std::isfinite(shape.length)) {
      os << "sample.length: cylinder length must be positive, found " << shape.length;
      throw UserError(os.str());
    }
  }
  // Positive sizes whose volume underflows to 0 (or overflows) in double precision: a random
  // packing's mean radius would be 0 (or infinite), and its relaxation never ends.
  const double v = shape.volume();
  if (!(v >= std::numeric_limits<double>::min()) || !std::isfinite(v)) {
    const bool radius_key = shape.kind == ShapeKind::cylinder &&
                            std::abs(std::log(shape.radius)) >= std::abs(std::log(shape.length));
    os << (shape.kind == ShapeKind::box ? "sample.size"
           : radius_key                 ? "sample.radius"
                                        : "sample.length")
       << ": the " << (shape.kind == ShapeKind::box ? "box" : "cylinder") << "'s volume, " << v
       << " m^3, is out of the range of double precision numbers (about 1e-308 to 1e308 m^3)";
    throw UserError(os.str());
  }
}

}  // namespace granosim
