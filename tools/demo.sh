#!/usr/bin/env bash
# The main job end to end, on the embedded defaults. Until the coupled DEM-FEM pipeline lands,
# this runs what exists: the DEM core on a ballast-sized deposition example, with ParaView
# output. It says so below.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-$root/out/demo}
"$root/tools/deps.sh"
"$root/tools/build.sh" > /dev/null
exe="${TRACKSETTLE_BUILD_DIR:-$root/build}/offline/cli/tracksettle-offline"
echo "demo: the coupled TPSA model, calibration and runtime are not built yet;"
echo "demo: running what exists: DEM deposition of ballast-sized discs into a box, and a small"
echo "demo: bonded ballast sample compacted lift by lift to 15.3 kN/m^3."
"$exe" dem --scene "$root/offline/examples/deposition.toml" --out "$out/deposition"
"$exe" sample --config "$root/offline/examples/small_sample.toml" --out "$out/sample"
echo
echo "demo: done. Outputs in $out/deposition:"
echo "  discs.csv walls.csv energy.csv contacts.csv run.json  (data)"
echo "  vtk/discs.pvd vtk/contacts.pvd vtk/walls.pvd          (open in ParaView; glyph discs by 'radius')"
echo "and in $out/sample: sample.toml (a scene), sample.json, layers.csv, psd.csv, grains.csv,"
echo "  vtk/discs.pvd (colour by 'grain'), vtk/bonds.pvd"
