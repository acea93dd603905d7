#!/usr/bin/env bash
# Ambient-record counts of Radiance (rpict) for the Mitsuba 3 Cornell box, against which
# Parallax's irrcache record counts are compared (docs/decisions/irrcache-record-counts.md).
# Usage: tools/radiance/run_counts.sh [OUTDIR]   (default /tmp/rad)
set -euo pipefail
OUT=${1:-/tmp/rad}
P=${PYRADIANCE:-/root/.pyenv/versions/3.11.7/lib/python3.11/site-packages/pyradiance}
export LD_LIBRARY_PATH=$P/lib RAYPATH=.:$P/lib PATH=$P/bin:$PATH
HERE=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$OUT" && cd "$OUT"
python3 "$HERE/cbox_to_rad.py" /work/shared/references/cornell-box-mitsuba3/scene-mi3.xml .
oconv cbox.rad > cbox.oct
getinfo -d cbox.oct
count() {  # records per level (column 10 of lookamb -d) and total
  lookamb -d "$1" | awk '$1 ~ /^-?[0-9.]+$/ && NF>=20 {n[$10]++; t++} END {s=""; for (l in n) s=s" L"l"="n[l]; print "total="t s}'
}
# ar "m" = matched to Parallax's min_spacing of 3 pixels: the smallest record spacing of
# Radiance is cusize*aa/ar (rpict(1) -ar); 3 px at the box centre (distance ~1080) is ~9
# units, cusize 559.2, so ar = 559.2*aa/9 = 62*aa.
for AB in 1 2; do
  for A in 0.5 0.25 0.125; do
    for AR in m 64 128; do
      [ "$AB" = 2 ] && [ "$AR" = 128 ] && continue
      R=$AR; [ "$AR" = m ] && R=$(python3 -c "print(round(559.2*$A/9))")
      F=ab${AB}_a${A}_ar${R}
      rm -f $F.amb
      /usr/bin/time -f "%e s" rpict -vf cbox.vf -x 256 -y 256 -ps 1 -pj 0 \
        -ab $AB -aa $A -ad 512 -as 0 -ar $R -af $F.amb cbox.oct > $F.hdr 2> $F.err
      echo "$F $(count $F.amb) $(tail -1 $F.err)"
    done
  done
done
