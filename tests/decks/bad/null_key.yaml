# A key that YAML reads as null, not as the name 'null'.
title: null key
sample:
  null: 3
