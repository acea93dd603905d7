#!/usr/bin/env bash
# Checks that the working tree renders bitwise the same images as a given commit.
#
#   tools/same_images.sh BASE_COMMIT [SHARED_DIR]
#
# Builds BASE_COMMIT (in a worktree under $TMPDIR) and the working tree, both in release
# mode, then renders every shared scene with `path`, `photon`, `irrcache` and `decomp` at
# 4 spp, seed 0, with each binary, to PFM (raw floats, no metadata), and compares the files
# byte for byte. Prints one line per render and exits 1 if any image differs or any render
# fails. The base commit's images are kept under $TMPDIR/parallax-same-images/BASE_SHA and
# reused by the next call. Environment: SPP (default 4), METHODS (default "path photon
# irrcache decomp"), SCENES (default: every scene file below), THREADS (default: all cores;
# the images must not depend on it), BASE_BIN (a binary already built from BASE_COMMIT, to
# skip building it). Both binaries must use the same ray-query backend: with Embree
# installed, run it as `PARALLAX_NO_EMBREE=1 tools/same_images.sh ...` when the base binary
# was built without it.
set -euo pipefail
cd "$(dirname "$0")/.."

base=${1:?usage: tools/same_images.sh BASE_COMMIT [SHARED_DIR]}
shared=${2:-../shared}
spp=${SPP:-4}
methods=${METHODS:-"path photon irrcache decomp"}
work=${TMPDIR:-/tmp}/parallax-same-images
mkdir -p "$work"

default_scenes="
$shared/scenes/cornell-box-mitsuba3/cbox.xml
$shared/scenes/cornell-box-mcguire-obj/CornellBox-Original.obj
$shared/scenes/veach-mis-mitsuba/mi.xml
$shared/scenes/matpreview-mitsuba3/matpreview.xml
$shared/scenes/veach-ajar-mitsuba/scene.xml
$shared/scenes/contemporary-bathroom-mitsuba/scene.xml
scenes/cornell-box.xml
"
scenes=${SCENES:-$default_scenes}

base_sha=$(git rev-parse "$base")
old_dir="$work/$base_sha"
new_dir="$work/working-tree"
mkdir -p "$old_dir" "$new_dir"
if [ -n "${BASE_BIN:-}" ]; then
  old=$BASE_BIN
else
  base_tree="$work/base-$base_sha"
  if [ ! -d "$base_tree" ]; then
    git worktree add --detach "$base_tree" "$base_sha" >/dev/null
  fi
  echo "building $base_sha" >&2
  (cd "$base_tree" && cargo build --release --quiet --bin parallax --target-dir "$work/target-base")
  old="$work/target-base/release/parallax"
fi
echo "building the working tree" >&2
cargo build --release --quiet --bin parallax
new="target/release/parallax"

thread_args=()
[ -n "${THREADS:-}" ] && thread_args=(--threads "$THREADS")

status=0
for scene in $scenes; do
  if [ ! -f "$scene" ]; then
    echo "skip   $scene (missing)"
    continue
  fi
  name=$(basename "$(dirname "$scene")")-$(basename "${scene%.*}")
  for method in $methods; do
    for side in old new; do
      bin=${!side}
      dir_var=${side}_dir
      out="${!dir_var}/$name-$method-spp$spp.pfm"
      [ "$side" = old ] && [ -s "$out" ] && continue
      "$bin" render "$scene" --integrator "$method" --spp "$spp" --seed 0 \
        --allow-unsupported --skip-missing "${thread_args[@]}" \
        -o "$out" >"${out%.pfm}.log" 2>&1 || {
        echo "FAIL   $name $method: the $side binary failed (see ${out%.pfm}.log)"
        rm -f "$out"
        status=1
        continue 2
      }
    done
    if cmp -s "$old_dir/$name-$method-spp$spp.pfm" "$new_dir/$name-$method-spp$spp.pfm"; then
      echo "same   $name $method"
    else
      echo "DIFFER $name $method"
      status=1
    fi
  done
done
exit $status
