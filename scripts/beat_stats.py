#!/usr/bin/env python3
"""Per-beat max/min of artery.Q_u (ml/s), artery.p_d and artery.p_u (mmHg) of a cosim CSV, and the
beat-to-beat change (max over the beat of |y_k(t) - y_{k-1}(t)|, resampled on the beat phase).
usage: beat_stats.py results.csv [t_c = 0.8]"""

import csv
import sys

from units import MMHG

path = sys.argv[1]
tc = float(sys.argv[2]) if len(sys.argv) > 2 else 0.8
with open(path) as f:
    r = csv.reader(f)
    head = next(r)
    cols = {k: head.index(k) for k in ("time", "artery.Q_u", "artery.p_d", "artery.p_u", "artery.R_mid")}
    rows = [[float(x[cols[k]]) for k in ("time", "artery.Q_u", "artery.p_d", "artery.p_u", "artery.R_mid")] for x in r if x]
beats = {}
for t, q, pd, pu, rm in rows:
    k = int(t / tc + 1e-9)
    beats.setdefault(k, []).append((t - k * tc, q * 1e6, pd / MMHG, pu / MMHG, rm * 1e3))
prev = None
print("beat  Q_u max/min (ml/s)   p_d max/min (mmHg)   p_u max/min (mmHg)  R_mid max (mm)  |dQ_u| |dp_d| vs previous beat")
for k in sorted(beats):
    b = beats[k]
    if b[-1][0] < 0.99 * tc - 1e-3:
        print(f"{k:3d}  (incomplete, ends at phase {b[-1][0]:.4f} s)")
        continue
    q = [x[1] for x in b]
    pd = [x[2] for x in b]
    pu = [x[3] for x in b]
    rm = [x[4] for x in b]
    line = f"{k:3d}  {max(q):8.2f} {min(q):8.2f}   {max(pd):8.3f} {min(pd):8.3f}   {max(pu):8.3f} {min(pu):8.3f}   {max(rm):8.4f}"
    if prev is not None:
        m = min(len(b), len(prev))
        dq = max(abs(b[i][1] - prev[i][1]) for i in range(m))
        dp = max(abs(b[i][2] - prev[i][2]) for i in range(m))
        line += f"   {dq:8.3f} {dp:8.4f}"
    print(line)
    prev = b
