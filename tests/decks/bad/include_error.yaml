# the error is in the included fragment and must point there
include: [include_error_fragment.yaml, include_missing_fragment.yaml]
sample:
  size: [4 um, 4 um, 4 um]
  spacing: 1 um
