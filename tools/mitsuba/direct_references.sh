#!/usr/bin/env bash
# Renders the direct-light references that `parallax bench --component indirect` subtracts
# from ref.exr: Mitsuba 3's path tracer with max_depth 2 (emission seen plus direct light at
# the first vertex), written as direct.exr and direct.meta.json beside each scene's ref.exr.
#   tools/mitsuba/direct_references.sh [SCENE_DIR...]
# Default: the Cornell box and veach-ajar under ../shared/references. Needs `pip install
# mitsuba` and, for the llvm_ad_rgb variant, Debian's libllvm19 (../shared/references/README.md).
#
# Where ref.meta.json records one render (its spp, pass_spp and seed), direct.exr is rendered
# with the same ones: the same camera rays and the same random numbers at the first vertex, so
# ref.exr - direct.exr holds exactly the indirect part of ref.exr's own paths. Independent
# renders would leave both images' noise in the difference, and where a pixel is partly an
# emitter that noise is far above the indirect light (Cornell box, at the lamp's edges: values
# down to -0.067 where the indirect light is 0.18; 60% of an indirect image's relMSE). The same
# is done for spp256.exr (spp256-direct.exr), whose difference gives the bench its noise floor.
# A merged ref (ref.meta.json's merged_from, as veach-ajar's) cannot be matched: its direct.exr
# is an independent render of 16384 spp, seed 3 (there the direct light is 0.2% of the image).
# Cornell box: about 2.5 minutes; veach-ajar: about 4. A scene that already has both is skipped.
set -euo pipefail
cd "$(dirname "$0")/../.."
SHARED=../shared
RENDER=$SHARED/tools/peers/mitsuba_render.py
[ -f "$RENDER" ] || { echo "error: $RENDER not found (is ../shared beside the checkout?)" >&2; exit 1; }
export DRJIT_LIBLLVM_PATH=${DRJIT_LIBLLVM_PATH:-/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1}
if [ $# -eq 0 ]; then
  set -- "$SHARED/references/cornell-box-mitsuba3" "$SHARED/references/veach-ajar-mitsuba"
fi

# The "spp pass_spp seed" of the render META.json records, or nothing if it is merged or unreadable.
render_settings() {
  python3 - "$1" <<'EOF'
import json, sys
try:
    m = json.load(open(sys.argv[1]))
except (OSError, ValueError):
    sys.exit(0)
if "merged_from" not in m and all(k in m for k in ("spp", "pass_spp", "seed")):
    print(m["spp"], m["pass_spp"], m["seed"])
EOF
}

# direct_of DIR IMAGE OUT: OUT.exr and OUT.meta.json, the direct light of DIR/IMAGE.exr's render
# (matched when its meta allows, else independent if INDEPENDENT is set, else nothing).
direct_of() {
  local dir=$1 image=$2 out=$3 independent=${4:-}
  if [ -f "$dir/$out.exr" ]; then
    echo "$dir/$out.exr exists, skipped"
    return
  fi
  local settings
  settings=$(render_settings "$dir/$image.meta.json")
  local args
  if [ -n "$settings" ]; then
    read -r spp pass_spp seed <<<"$settings"
    args=(--spp "$spp" --pass-spp "$pass_spp" --seed "$seed")
    echo "$dir/$out.exr: matched to $image.exr ($spp spp in passes of $pass_spp, seed $seed)"
  elif [ -n "$independent" ]; then
    args=(--spp 16384 --pass-spp 64 --seed 3)
    echo "$dir/$out.exr: $image.exr is not one render; independent, 16384 spp, seed 3"
  else
    echo "$dir/$out.exr: $image.exr is not one render; not made"
    return
  fi
  # Rendered to a temporary name and renamed, so an interrupted run leaves no partial image.
  python3 "$RENDER" "$dir/scene-mi3.xml" "$dir/$out.partial.exr" "${args[@]}" --max-depth 2 \
    --meta "$dir/$out.partial.meta.json"
  mv "$dir/$out.partial.meta.json" "$dir/$out.meta.json"
  mv "$dir/$out.partial.exr" "$dir/$out.exr"
}

for dir in "$@"; do
  [ -f "$dir/scene-mi3.xml" ] || { echo "error: $dir/scene-mi3.xml not found" >&2; exit 1; }
  direct_of "$dir" ref direct independent
  if [ -f "$dir/spp256.exr" ]; then
    direct_of "$dir" spp256 spp256-direct
  fi
done
