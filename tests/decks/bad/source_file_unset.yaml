# source file without file; source list without list.elements is in source_list_unset.yaml
sample:
  source: file
beam:
  young_modulus: 100 GPa
  radius_ratio: 0.5
