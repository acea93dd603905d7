#!/usr/bin/env bash
# Renders one shared scene with several settings and prints one row per setting:
# relMSE, robust relMSE and mean-luminance ratio against the Mitsuba reference, time and
# the method's counts.
#   tools/decomp_sweep.sh SCENE_DIR SPP "--integrator decomp --set threshold=20" ...
# SCENE_DIR names a folder of ../shared/references; BIN overrides the binary, OUT the
# scratch folder.
set -uo pipefail
cd "$(dirname "$0")/.."
D=$1; SPP=$2; shift 2
OUT=${OUT:-/tmp/parallax-sweep}; mkdir -p "$OUT"
S=../shared/references/$D/scene-mi3.xml; R=../shared/references/$D/ref.exr
for v in "$@"; do
  ${BIN:-./target/release/parallax} render $S $v --spp $SPP -o $OUT/${TAG:-v}.exr --stats $OUT/${TAG:-v}.json --allow-unsupported --skip-missing >$OUT/${TAG:-v}.log 2>&1 || { echo "$v FAILED"; tail -3 $OUT/${TAG:-v}.log; continue; }
  c=$(${BIN:-./target/release/parallax} compare $OUT/${TAG:-v}.exr $R --json | python3 -c "import json,sys; d=json.load(sys.stdin); print('relMSE %.5f robust %.5f lum %.4f' % (d['rel_mse'], d['robust_rel_mse'], d['mean_luminance_ratio']))")
  st=$(python3 -c "
import json; d=json.load(open('$OUT/${TAG:-v}.json')); c=d.get('counts',{}); s=d['seconds']
print('t %.2f samples %s viable %.1f near_tris %s' % (d['total_seconds'], c.get('far_samples','-'), c.get('mean_viable_triangles',0), c.get('near_triangles','-')), ' '.join('%s=%.2f' % (k,v) for k,v in s.items() if v > 0.05))")
  echo "$D | $v | $c | $st"
done
