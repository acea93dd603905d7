#!/usr/bin/env python3
"""Radiance picture (.hdr) -> PFM, so `parallax compare` can read it.
Needs pvalue on PATH. Usage: hdr_to_pfm.py IN.hdr OUT.pfm"""
import subprocess, sys
import numpy as np

src, dst = sys.argv[1], sys.argv[2]
res = subprocess.run(["getinfo", "-d", src], capture_output=True, text=True).stdout.split()
# getinfo -d prints "file: -Y h +X w"
h, w = int(res[-3]), int(res[-1])
raw = subprocess.run(["pvalue", "-h", "-H", "-df", "-o", src], capture_output=True, check=True).stdout
img = np.frombuffer(raw, dtype=np.float32).reshape(h, w, 3)  # top row first
with open(dst, "wb") as f:
    f.write(b"PF\n%d %d\n-1.0\n" % (w, h))
    f.write(np.ascontiguousarray(img[::-1]).astype("<f4").tobytes())  # PFM: bottom row first
print("%s: %dx%d mean RGB %s" % (dst, w, h, img.reshape(-1, 3).mean(0)))
