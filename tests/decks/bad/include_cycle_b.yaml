# fragment (no .expected): includes the deck that includes it
include:
  - include_cycle.yaml
