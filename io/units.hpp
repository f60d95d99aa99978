// Physical quantities in decks: a plain number is SI; a string "VALUE UNIT" or "VALUEUNIT"
// ("72.5 GPa", "10 um", "0.3 m/s") is converted to SI. Prefixes p n u µ μ m k M G T apply to
// the base units m, s, m/s, Pa, N, J (c only to m); densities take kg/m^3 or g/cm^3,
// angular velocities rad/s or deg/s.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace granosim {

enum class Dimension {
  none,
  length,
  time,
  velocity,
  pressure,
  force,
  density,
  angular_velocity,
  energy,
  rate,  // 1/s (a strain rate)
};

const char* dimension_name(Dimension dim);  // "length", "pressure", ...; "number" for none
const char* si_unit(Dimension dim);         // "m", "Pa", ...; "" for none
std::string dimension_description(Dimension dim);  // "a length (m)", "a number"

// A plain number (no unit): decimal or scientific, optional sign, ".inf"/"inf" allowed;
// nullopt when the text is not exactly one number.
std::optional<double> parse_plain_number(std::string_view text);

struct QuantityParse {
  bool ok = false;
  double value = 0.0;  // SI
  std::string error;   // on failure: "expected a length (m), found '10 GPa' (a pressure)"
};

// Parses `text` as a quantity of dimension `dim`. A bare number is taken as SI; for
// Dimension::none only bare numbers are accepted.
QuantityParse parse_quantity(std::string_view text, Dimension dim);

}  // namespace granosim
