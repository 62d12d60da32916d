"""Two day-long 1-second IAGA-2002 files from the real BOU minute data, for the comparison
benchmark: the reference is 2016-01-02 of BOU201601vmin.min resampled to 1 s (linear between
the minutes, so the day keeps its real variation), the candidate the same with a known scale and
offset on every vector component, both rounded to the format's 0.01 nT.

usage: make_day_files.py MONTH.min OUT_DIR SCALE OFFSET_NT
Prints the two paths. Standard library only.
"""
import datetime as dt
import os
import sys

month, out_dir, scale, offset = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4])
day = dt.date(2016, 1, 2)
header, minutes = [], []
with open(month) as f:
    for line in f:
        if not minutes and not line[:4].isdigit():
            if not line.startswith("DATE"):
                header.append(line.rstrip("\n"))
            else:
                columns = line.rstrip("\n")
            continue
        if not line[:4].isdigit():
            continue
        t = dt.datetime.strptime(line[:19], "%Y-%m-%d %H:%M:%S")
        if t.date() == day or t == dt.datetime.combine(day + dt.timedelta(days=1), dt.time()):
            minutes.append((t, [float(v) for v in line[30:].split()]))


def fmt(v):
    return "%10.2f" % v


def write(path, transform):
    with open(path, "w") as f:
        for h in header:
            if h.startswith(" Data Interval Type"):
                h = (" Data Interval Type     %-37s|" % "1-second (resampled from minutes)")
            f.write(h + "\n")
        f.write(columns + "\n")
        for i in range(len(minutes) - 1):
            (t0, a), (_, b) = minutes[i], minutes[i + 1]
            for s in range(60):
                w = s / 60.0
                values = []
                for k in range(4):
                    if a[k] >= 88888 or b[k] >= 88888:
                        values.append(99999.0)
                    else:
                        values.append(round(transform(k, a[k] + w * (b[k] - a[k])), 2))
                t = t0 + dt.timedelta(seconds=s)
                f.write("%s %03d   %s%s%s%s\n" % (
                    t.strftime("%Y-%m-%d %H:%M:%S.000"), t.timetuple().tm_yday,
                    fmt(values[0]), fmt(values[1]), fmt(values[2]), fmt(values[3])))


os.makedirs(out_dir, exist_ok=True)
reference = os.path.join(out_dir, "BOU20160102vsec.sec")
candidate = os.path.join(out_dir, "LEM20160102vsec.sec")
write(reference, lambda k, v: v)
write(candidate, lambda k, v: v * scale + offset if k < 3 else v)
print(reference)
print(candidate)
