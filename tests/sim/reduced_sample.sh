# Sourced by the sim tests: `reduced_sample EXE DIR` empties DIR, enters it, and prepares there the
# reduced model's sample (small_sample.toml, in ./sample) on one thread; `examples` is the
# examples folder, `fail MESSAGE` ends the test.
examples=$(cd "$(dirname "${BASH_SOURCE[0]}")/../../offline/examples" && pwd)
fail() { echo "FAIL: $*"; exit 1; }
reduced_sample() {
  rm -rf "$2"; mkdir -p "$2"; cd "$2" || fail "cd $2"
  export OMP_NUM_THREADS=1
  "$1" sample --config "$examples/small_sample.toml" --out sample --quiet --no-vtk > /dev/null || fail "sample exit $?"
}
