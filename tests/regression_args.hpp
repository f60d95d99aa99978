// The shortened runs of the deck-regression tests and of their reference curves in
// tests/reference/: scripts/update_references reads these two lines, so that the references
// are made with the settings the tests compare against. Regenerate the references after a
// deliberate change of the physics, of the sample generation or of a deck (say why in the
// commit message).
#pragma once

namespace granosim::test {

// decks/bar_pull.yaml (tests/test_cli.cpp)
inline constexpr const char* kBarPullRegressionArgs =
    " --quiet --set stop.max_steps=2000 --set output.fields=false";
// decks/indentation_quick.yaml (tests/test_indentation_deck.cpp)
inline constexpr const char* kQuickRegressionArgs =
    " --quiet --set stop.max_steps=9000 --set output.fields=false";

}  // namespace granosim::test
