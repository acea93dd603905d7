#!/usr/bin/env bash
# Renders every shared scene that has a Mitsuba 3 reference at equal spp and compares:
#   tools/reference_check.sh [SPP] [OUTDIR]
# Writes OUTDIR/<scene>.exr, a PNG per scene into docs/gallery/, `parallax info` of every
# shared scene into docs/gallery/info/, and prints one table row per scene: our relMSE and
# robust relMSE against ref.exr, Mitsuba's own SPP render's, their ratios, mean luminance.
set -euo pipefail
cd "$(dirname "$0")/.."
SPP=${1:-64}
OUT=${2:-/tmp/parallax-refcheck}
SHARED=../shared
BIN=target/release/parallax
cargo build --release -q -p parallax-cli
mkdir -p "$OUT" docs/gallery/info
json() { python3 -c "import json,sys; d=json.load(sys.stdin); print(d['$1'])"; }
printf '| scene | spp | time s | relMSE | Mitsuba relMSE | ratio | robust | Mitsuba robust | ratio | mean-lum ratio |\n|---|---|---|---|---|---|---|---|---|---|\n'
for dir in "$SHARED"/references/*/; do
  name=$(basename "$dir")
  [ -f "$dir/scene-mi3.xml" ] || continue
  $BIN render "$dir/scene-mi3.xml" --spp "$SPP" --seed 1 -o "$OUT/$name.exr" --stats "$OUT/$name.json" \
      --allow-unsupported --skip-missing >"$OUT/$name.log" 2>&1
  $BIN render "$dir/scene-mi3.xml" --spp "$SPP" --seed 1 -o "docs/gallery/$name.png" \
      --allow-unsupported --skip-missing >/dev/null 2>&1
  ours=$($BIN compare "$OUT/$name.exr" "$dir/ref.exr" --json)
  mits=$($BIN compare "$dir/spp$SPP.exr" "$dir/ref.exr" --json 2>/dev/null || echo '{"rel_mse": NaN, "robust_rel_mse": NaN}')
  t=$(json total_seconds <"$OUT/$name.json")
  python3 - "$name" "$SPP" "$t" "$ours" "$mits" <<'PY'
import json, sys
name, spp, t, a, b = sys.argv[1], sys.argv[2], float(sys.argv[3]), json.loads(sys.argv[4]), json.loads(sys.argv[5])
r = a["rel_mse"] / b["rel_mse"]; rr = a["robust_rel_mse"] / b["robust_rel_mse"]
print(f"| {name} | {spp} | {t:.1f} | {a['rel_mse']:.4g} | {b['rel_mse']:.4g} | {r:.2f} | {a['robust_rel_mse']:.4g} | {b['robust_rel_mse']:.4g} | {rr:.2f} | {a['mean_luminance_ratio']:.4f} |")
PY
done
for scene in "$SHARED"/scenes/*/*.xml "$SHARED"/scenes/*/*.obj; do
  rel=${scene#"$SHARED"/scenes/}
  $BIN info "$scene" --allow-unsupported --skip-missing >"docs/gallery/info/${rel//\//__}.txt" 2>&1 || true
done
