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
# After planning, the seamount's sonar is mounted at the vehicle's mid-height (sonar.mount_z_m 0):
# Ω is the distance kept at the vehicle's own depth, and on the seamount's flank (about 1 m out per
# 0.5 m of depth) a sonar 0.3 m above the origin sees the flank ~0.3 m farther than it is there.
sed -i 's/^  mount_z_m: -0.3$/  mount_z_m: 0.0/' missions/seamount.yaml
sed -i '1i # l'"'"'Amarrador-like seamount, the paper'"'"'s two loops (Omega 5 m, 33 and 31 m); made by\n# scripts/make_missions.sh, then sonar.mount_z_m set to 0.0 (mid-height; see the script).' \
  missions/seamount.yaml
"$AUVCOVER" plan bathymetry/pool.obj -o missions/pool.yaml --name pool --file-frame ned \
  --offset-m 1.5 --aperture-deg 60 --levels-m 4 --sonar-max-range-m 10 --quiet
echo "wrote missions/seamount.yaml missions/pool.yaml"
