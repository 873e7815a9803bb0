#!/usr/bin/env python3
"""bpvf at KG 0.1 / 0.15 / 0.5 % from klt_probe CSV output (one or more files; rows grouped by
name), interpolated on the lower envelope, linear in (log KG, bpvf), as the RD benchmark does.
usage: klt_at_kg.py FILE.csv... [--targets 0.1,0.15,0.5]"""
import csv, math, sys
from collections import defaultdict


def at(points, target):
    pts = sorted(points)  # (kg, bpvf)
    env = []
    for kg, b in pts:  # lower envelope: keep a point only where bpvf falls as KG grows
        if not env or b < env[-1][1]:
            env.append((kg, b))
    for (k0, b0), (k1, b1) in zip(env, env[1:]):
        if k0 <= target <= k1:
            return b0 + (b1 - b0) * (math.log(target) - math.log(k0)) / (math.log(k1) - math.log(k0))
    return float('nan')


def main():
    files = [a for a in sys.argv[1:] if not a.startswith('--')]
    targets = [0.1, 0.15, 0.5]
    for a in sys.argv[1:]:
        if a.startswith('--targets='):
            targets = [float(x) for x in a.split('=', 1)[1].split(',')]
    groups = defaultdict(list)
    extra = defaultdict(list)
    for f in files:
        for row in csv.DictReader(open(f)):
            key = (row['name'], row['window'])
            groups[key].append((float(row['kg']), float(row['bpvf'])))
            extra[key].append(row)
    for key, pts in groups.items():
        vals = ' '.join(f'{at(pts, t):6.3f}' for t in targets)
        ks = '/'.join(r['mean_k'] for r in extra[key])
        print(f'{key[0]:40s} W={key[1]:>4s} bpvf@{targets}: {vals}   K: {ks}')


if __name__ == '__main__':
    main()
