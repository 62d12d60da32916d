"""The comparison as an observatory does it with MagPy: read both IAGA-2002 files, difference
the components at common times, mean and standard deviation. Prints JSON.

usage: magpy_compare.py REFERENCE CANDIDATE
"""
import json
import math
import sys

from magpy.stream import read

reference, candidate = read(sys.argv[1]), read(sys.argv[2])
out = {}
for key in ("x", "y", "z"):
    r = dict(zip(reference._get_column("time"), reference._get_column(key)))
    diffs = []
    for t, v in zip(candidate._get_column("time"), candidate._get_column(key)):
        w = r.get(t)
        if w is not None and not math.isnan(float(v)) and not math.isnan(float(w)):
            diffs.append(float(v) - float(w))
    n = len(diffs)
    mean = sum(diffs) / n
    std = math.sqrt(sum((d - mean) ** 2 for d in diffs) / (n - 1))
    out[key] = {"pairs": n, "mean": mean, "std": std}
print(json.dumps(out))
