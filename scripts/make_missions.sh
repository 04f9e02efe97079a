#!/usr/bin/env bash
# Regenerate the embedded missions with the CLI (issue 2 §5), from the repository root:
#   scripts/make_missions.sh
# seamount: the paper's l'Amarrador plan (Ω = 5 m, α = 60°, loops 5 m and 3 m below the
#   28 m summit: 33 and 31 m).
# pool: the CIRS pool at 4 m depth, Ω = δh = 1.5 m, sonar range cut to 10 m (16 × 8 m pool).
set -euo pipefail
cd "$(dirname "$0")/.."
AUVCOVER="${AUVCOVER:-auvcover}"
"$AUVCOVER" plan bathymetry/seamount.xyz -o missions/seamount.yaml --name seamount \
  --offset-m 5 --aperture-deg 60 --levels-m 33,31 --quiet
"$AUVCOVER" plan bathymetry/pool.obj -o missions/pool.yaml --name pool --file-frame ned \
  --offset-m 1.5 --aperture-deg 60 --levels-m 4 --sonar-max-range-m 10 --quiet
echo "wrote missions/seamount.yaml missions/pool.yaml"
