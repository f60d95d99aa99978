// Two error channels (STYLE.md): UserError for bad input (exit 2), NumericalError for a
// detected blow-up (exit 3), and GRANOSIM_CHECK for broken invariants (exit 1, with location).
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace granosim {

// Bad deck, bad command line, missing or malformed file. The message is complete and
// meant for the user; it already names the place (file:line:column, key path).
class UserError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The simulation became unstable (NaN/Inf, runaway kinetic energy).
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// An internal invariant failed: a bug, not a user mistake.
class InternalError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

[[noreturn]] inline void fail_check(const char* expr, const char* file, int line,
                                    const std::string& msg) {
  std::ostringstream os;
  os << "internal error: check '" << expr << "' failed at " << file << ":" << line;
  if (!msg.empty()) os << ": " << msg;
  throw InternalError(os.str());
}

}  // namespace granosim

#define GRANOSIM_CHECK(expr, msg)                                        \
  do {                                                                   \
    if (!(expr)) ::granosim::fail_check(#expr, __FILE__, __LINE__, msg); \
  } while (false)
