#!/usr/bin/env bash
# Every kind of file `cascade run` writes for ParaView, binary (the default) and ASCII — sphere,
# mesh, SPH (alone and a world's fluid), spring-mass, fire,
# vortex and passive-particle frames, walls.vtp, boundary.vtp, the .pvd series — read back with
# VTK's own reader (tests/io/vtk_readback.py), after a short run of each example scene; then a
# resumed run's series: every frame once, in order, the stats without a duplicate step.
# ctest passes the binary, the scenes folder and Debian's python3 (with python3-vtk9).
set -euo pipefail
cascade=$1 scenes=$2 python=$3
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
dirs=()
for scene in settling_pile cubes-on-plane spheres-on-cubes stones-in-water jelly-on-marbles smoke-past-boulders smoke-ring-meets-ball rotating-drum hopper-discharge conveyor wet-granules sticky-powder sph-dam-break spring-mass-jelly fire-campfire vortex-ring vortex-smoke-ring; do
  "$cascade" run "$scenes/$scene.toml" --steps 20 --out "$work/$scene" > "$work/$scene.log" 2>&1 ||
    { cat "$work/$scene.log"; fail "$scene did not run"; }
  dirs+=("$work/$scene")
done

# Contacts as lines, the particles' stress and coordination, coarse-grained fields ([output]
# contacts, stress, fields).
forces="$work/forces.toml"
sed 's/^\[output\]/[output]\ncontacts = true\nstress = true\nfields = { cell = 0.005 }/' "$scenes/settling_pile.toml" > "$forces"
"$cascade" run "$forces" --steps 400 --out "$work/forces" > "$work/forces.log" 2>&1 || { cat "$work/forces.log"; fail "contacts output"; }
ls "$work/forces"/contacts_*.vtp > /dev/null 2>&1 || fail "no contacts_NNNNNN.vtp"
ls "$work/forces"/contacts_*.csv > /dev/null 2>&1 || fail "no contacts_NNNNNN.csv"
ls "$work/forces"/fields_*.vti > /dev/null 2>&1 || fail "no fields_NNNNNN.vti"
dirs+=("$work/forces")

# The same files as text ([output] format = "ascii"): spheres with contacts, stress and fields,
# a mesh scene, SPH with its boundary, a world with a fluid.
with_ascii() {  # SCENE.toml -> a copy that writes ASCII
  local out="$work/ascii-$(basename "$1")"
  if grep -q '^\[output\]' "$1"; then sed 's/^\[output\]/[output]\nformat = "ascii"/' "$1" > "$out"
  else { cat "$1"; printf '\n[output]\nformat = "ascii"\n'; } > "$out"; fi
  echo "$out"
}
for scene in "$forces" "$scenes/cubes-on-plane.toml" "$scenes/sph-dam-break.toml" "$scenes/stones-in-water.toml"; do
  name=ascii-$(basename "$scene" .toml)
  "$cascade" run "$(with_ascii "$scene")" --steps 20 --out "$work/$name" > "$work/$name.log" 2>&1 ||
    { cat "$work/$name.log"; fail "$name did not run"; }
  grep -q 'format="ascii"' "$work/$name"/*_000000.vtp || fail "$name: its frames are not ASCII"
  grep -q 'format="appended"' "$work/$name"/*.vtp && fail "$name: a binary frame among the ASCII ones"
  dirs+=("$work/$name")
done
grep -q 'format="appended"' "$work/settling_pile/particles_000000.vtp" || fail "the default frames are not binary"

# Resumed into its own folder: 40 steps with frames every 10 and checkpoints every 20, resumed
# from step 20 (the rows and frames after it dropped first), must equal the uninterrupted run.
pile="$work/pile.toml"
sed -e '/^\[output\]/,/^\[/{/^every\|^checkpoint_every\|^keep_checkpoints/d}' "$scenes/settling_pile.toml" > "$pile"
grep -q '^\[output\]' "$pile" || printf '\n[output]\n' >> "$pile"
sed -i 's/^\[output\]/[output]\nevery = 10\ncheckpoint_every = 20\nkeep_checkpoints = 0/' "$pile"
"$cascade" run "$pile" --steps 40 --out "$work/whole" > /dev/null 2>&1 || fail "the uninterrupted run"
"$cascade" run "$pile" --steps 40 --out "$work/resumed" > /dev/null 2>&1 || fail "the first run"
"$cascade" run "$pile" --steps 40 --out "$work/resumed" --resume "$work/resumed/checkpoint_000020.bin" > /dev/null 2>&1 ||
  fail "the resumed run"
cmp "$work/whole/stats.csv" "$work/resumed/stats.csv" || fail "the resumed stats.csv differs from the uninterrupted one"
cmp "$work/whole/particles.pvd" "$work/resumed/particles.pvd" || fail "the resumed particles.pvd differs"
cmp "$work/whole/trajectory.csv" "$work/resumed/trajectory.csv" || fail "the resumed trajectory.csv differs"
dirs+=("$work/resumed")
ls "$work"/*/*.tmp > /dev/null 2>&1 && fail "temporary files were left behind: $(ls "$work"/*/*.tmp)"
"$python" "$here/vtk_readback.py" "${dirs[@]}"
