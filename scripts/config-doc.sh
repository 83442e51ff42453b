#!/usr/bin/env bash
# Regenerates docs/config.md from the option table (src/twintex/pipeline/texture_config.cc):
#   scripts/config-doc.sh [BUILD_DIR]      (default build/; run after building)
# ctest's ConfigDocTest fails while the committed file differs from what this writes.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
{
  cat <<'HEADER'
# Configuration (`twintex texture --config FILE.yaml`)

Every key is optional; defaults are the authors' released values (../shared/paper/parameters.md),
and "ours" marks what the paper does not have. Bad values end with
`twintex: error: FILE: key: problem` and exit code 2, and so does an unknown section or key
(`stitch.enable: unknown key (did you mean stitch.enabled?)`), a section that is not a mapping
(`views: 5`), a value of the wrong type, a number that is not finite or outside its range
(`views.max_view_angle_deg: 95 is out of range (must be in (0, 90])`; each number's range closes
its comment below) and a word not among its choices
(`inpaint.backend: unknown value 'diffusion' (one of: structure, mmrp, telea, shiftmap)`).

Every option is declared once, in the option table (src/twintex/pipeline/texture_config.cc): its
key, default, range or choices and help; the reader, this page, `twintex config --dump` and the
`settings` of report.json come from it. (The option structs' `Check()` still repeat the
single-field rules, as the guard of library callers and of `twintex inpaint`, which do not read
a config file; a value outside its range never reaches them from a file.) The
block below is `twintex config --dump`: every key with its default, itself a valid config file
(`twintex config --dump --config FILE` prints a file's options resolved). This page is generated
by `scripts/config-doc.sh`; ctest checks that it is current.

```yaml
HEADER
  "$BUILD/bin/twintex" config --dump
  echo '```'
} > docs/config.md.new
mv docs/config.md.new docs/config.md
