"""What `taratura iaga stats` computes, done with MagPy in its own process: read the IAGA-2002
file, then per channel the count of missing values and the mean, min and max of the others.
Times only the read and the statistics (not Python's start or MagPy's import): MagPy at its
best, in-process. Prints JSON: the median of RUNS timings in ms, and the statistics.

usage: magpy_stats.py FILE RUNS
"""
import json
import math
import sys
import time

from magpy.stream import read

path, runs = sys.argv[1], int(sys.argv[2])
timings = []
for _ in range(runs):
    start = time.perf_counter()
    stream = read(path)
    stats = {}
    for key in ("x", "y", "z", "f"):
        values = [float(v) for v in stream._get_column(key)]
        present = [v for v in values if not math.isnan(v)]
        if not present:
            continue
        stats[key] = {
            "missing": len(values) - len(present),
            "mean": sum(present) / len(present),
            "min": min(present),
            "max": max(present),
        }
    timings.append((time.perf_counter() - start) * 1000.0)
timings.sort()
print(json.dumps({"median_ms": timings[len(timings) // 2], "records": len(stream), "stats": stats}))
