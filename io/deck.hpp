// Deck loading: YAML file (+ includes, + --set overrides) -> validated RunConfig.
// Every key is declared in io/schema.cpp; all errors of a deck are collected in one pass.
#pragma once

#include <string>
#include <vector>

#include "core/state/config.hpp"
#include "core/state/error.hpp"

namespace granosim {

// All problems of one deck, one per line: "FILE:LINE:COL: KEY.PATH: expected X, found Y"
// ("--set KEY=VALUE: ..." for command-line overrides, "FILE: cannot open deck").
class DeckError : public UserError {
 public:
  explicit DeckError(std::vector<std::string> msgs);
  std::vector<std::string> messages;
};

struct DeckResult {
  RunConfig config;
  std::string resolved_text;  // YAML of every declared key, SI numbers; also config.deck_text
  std::string source_path;
  // Settings that are valid but have no effect here ("FILE:LINE:COL: key: has no effect:
  // why"), e.g. a failure threshold while failure.criterion is left at none; the commands
  // print them on stderr and go on.
  std::vector<std::string> warnings;
};

// The command a deck is loaded for. `calibrate` runs its own failure settings (its elastic
// steps without failure, its failure step at each threshold it tries), so it does not need
// the deck's failure threshold: after `granosim calibrate` of the elastic part, the fragment
// holds no failure section until the failure step writes one. Every other command needs it.
enum class DeckUse { run, calibrate };

// Loads the deck at `path`, merges its includes, applies `overrides` ("key.path=value",
// e.g. "boundary[1].velocity=[0, -1, 0]", "beam.young_modulus=10 GPa"; an empty value
// restores the default), validates every key and maps it to RunConfig. Writes nothing.
// Throws DeckError listing every error found.
DeckResult load_deck(const std::string& path, const std::vector<std::string>& overrides = {},
                     DeckUse use = DeckUse::run);

}  // namespace granosim
