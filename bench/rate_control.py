#!/usr/bin/env python3
"""Rate control and allocation benchmarks; run through bench/rate_control.sh.

sweep:   --bpvf R and --kg E on every sequence and profile: achieved against target,
         relative error, and the allocation's predicted against actual stream bits.
uniform: at equal rate, the KG error of the model-based allocation (--bpvf R) against the
         best single uniform step for all subbands (--quality Q, Q found by bisection so
         that the rate matches within 1 %, the KG error then interpolated to the
         allocation's exact rate).

Every encode's report (-r) gives bytes, bpvf and the KG error of the reconstruction, which
is exactly the decoder's output. Writes CSVs into bench/results and Markdown tables to
stdout, or between <!-- rate:begin --> / <!-- rate:end --> (sweep) and
<!-- uniform:begin --> / <!-- uniform:end --> (uniform) of --md FILE.
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys
import tempfile
import time

# The machine line and the commit, as the RD benchmark writes them.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "rd"))
from rd_benchmark import git_head as commit, machine  # noqa: E402

SEQUENCES = ["chicken", "cow", "horse-gallop", "samba"]
PROFILES = ["default", "paper"]
BPVF_TARGETS = [0.5, 1, 2, 4, 8]
KG_TARGETS = [0.05, 0.1, 0.2, 0.5, 1, 2]
UNIFORM_RATES = [1, 2, 4]
BPVF_TOLERANCE = 0.03
KG_TOLERANCE = 0.05


class Encoder:
    def __init__(self, binary, data, work):
        self.binary, self.data, self.work = binary, data, work
        self.count = 0

    def encode(self, seq, profile, *mode):
        out = os.path.join(self.work, "x.msq")
        report = os.path.join(self.work, "x.json")
        cmd = [self.binary, "encode", "-i", os.path.join(self.data, seq, seq + ".pc2"), "--mesh",
               os.path.join(self.data, seq, seq + ".obj"), "-o", out, "-y", "--profile", profile, "-r", report]
        cmd += [str(m) for m in mode]
        start = time.time()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        self.count += 1
        with open(report) as f:
            j = json.load(f)
        j["wall_seconds"] = time.time() - start
        return j


def fmt(x, digits=3):
    return ("%%.%df" % digits) % x


def sweep(enc, seqs, profiles, results):
    rows = []
    for seq in seqs:
        for profile in profiles:
            for kind, targets in (("bpvf", BPVF_TARGETS), ("kg", KG_TARGETS)):
                for t in targets:
                    j = enc.encode(seq, profile, "--" + kind, t)
                    achieved = j["bpvf"] if kind == "bpvf" else j["kg_error_percent"]
                    row = {
                        "sequence": seq, "profile": profile, "mode": kind, "target": t,
                        "achieved": achieved, "relative_error": achieved / t - 1,
                        "bpvf": j["bpvf"], "kg_error_percent": j["kg_error_percent"],
                        "bytes": j["bytes"], "attempts": j["attempts"],
                        "predicted_bits": j["predicted_bits_total"],
                        "actual_stream_bits": j["actual_stream_bits_total"],
                        "seconds": j["wall_seconds"],
                    }
                    rows.append(row)
                    print("%s %s --%s %g: %.4f (%+.2f %%), %.1f s" % (seq, profile, kind, t, achieved,
                                                                    100 * row["relative_error"], row["seconds"]),
                          file=sys.stderr)
    path = os.path.join(results, "rate_control.csv")
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    return rows


def sweep_markdown(rows):
    out = []
    for kind, targets, tol, unit in (("bpvf", BPVF_TARGETS, BPVF_TOLERANCE, "bpvf"),
                                     ("kg", KG_TARGETS, KG_TOLERANCE, "KG %")):
        out.append("")
        out.append("#### `--%s`: achieved %s (relative error), target within %d %%" % (kind, unit, round(100 * tol)))
        out.append("")
        out.append("| sequence | profile | " + " | ".join("%g" % t for t in targets) + " | worst |")
        out.append("| --- | --- | " + " | ".join("---:" for _ in targets) + " | ---: |")
        for seq in dict.fromkeys(r["sequence"] for r in rows):
            for profile in dict.fromkeys(r["profile"] for r in rows):
                cells, worst = [], 0.0
                for t in targets:
                    r = next((r for r in rows if r["sequence"] == seq and r["profile"] == profile and
                              r["mode"] == kind and r["target"] == t), None)
                    if r is None:
                        cells.append("")
                        continue
                    e = r["relative_error"]
                    worst = max(worst, abs(e))
                    cell = "%s (%+.1f %%)" % (fmt(r["achieved"], 3 if kind == "bpvf" else 4), 100 * e)
                    if abs(e) > tol:
                        cell = "**" + cell + "**"
                    cells.append(cell)
                out.append("| %s | %s | %s | %.1f %% |" % (seq, profile, " | ".join(cells), 100 * worst))
        sel = [r for r in rows if r["mode"] == kind]
        misses = [r for r in sel if abs(r["relative_error"]) > tol]
        out.append("")
        out.append("%d of %d points within %d %%; largest miss %.2f %%%s." % (
            len(sel) - len(misses), len(sel), round(100 * tol), 100 * max(abs(r["relative_error"]) for r in sel),
            "" if not misses else " (bold: " + ", ".join("%s %s %g" % (r["sequence"], r["profile"], r["target"])
                                                       for r in misses) + ")"))
    # How well the (corrected) model predicted the coefficient streams.
    out.append("")
    out.append("Allocation's predicted / actual bits of the coefficient streams (whole file), median and range "
               "over the points of each profile:")
    out.append("")
    for profile in dict.fromkeys(r["profile"] for r in rows):
        ratios = sorted(r["predicted_bits"] / r["actual_stream_bits"] for r in rows
                        if r["profile"] == profile and r["predicted_bits"])
        if ratios:
            out.append("- %s: median %.3f, %.3f to %.3f" % (profile, ratios[len(ratios) // 2], ratios[0], ratios[-1]))
    return out


def config_name(config):
    profile, _, plan = config.partition(":")
    return profile + (", --rate-plan " + plan if plan else "")


def uniform(enc, seqs, configs, rates, results, tolerance=0.01):
    rows = []
    for seq in seqs:
        for config in configs:
            profile, _, plan = config.partition(":")
            for rate in rates:
                a = enc.encode(seq, profile, "--bpvf", rate, *(["--rate-plan", plan] if plan else []))
                target = a["bpvf"]
                # Bisection on --quality (the rate grows with it), keeping the closest points on
                # either side of the allocation's exact rate.
                lo, hi = 0.0, 24.0
                below = above = None
                tries = 0
                for tries in range(1, 25):
                    q = 0.5 * (lo + hi)
                    u = enc.encode(seq, profile, "--quality", "%.6f" % q)
                    point = (u["bpvf"], u["kg_error_percent"], q)
                    if u["bpvf"] > target:
                        hi, above = q, point
                    else:
                        lo, below = q, point
                    if below and above and above[0] - below[0] <= tolerance * target:
                        break
                if not (below and above):
                    raise RuntimeError("no uniform step brackets %s %s %g" % (seq, profile, rate))
                # Equal rate: interpolate log KG linearly in bpvf between the bracketing points.
                f = (target - below[0]) / (above[0] - below[0]) if above[0] > below[0] else 0.0
                kg_uniform = math.exp(math.log(below[1]) * (1 - f) + math.log(above[1]) * f)
                q_uniform = below[2] * (1 - f) + above[2] * f
                row = {
                    "sequence": seq, "profile": config_name(config), "target_bpvf": rate, "allocation_bpvf": target,
                    "allocation_kg": a["kg_error_percent"], "uniform_quality": q_uniform,
                    "uniform_bpvf_below": below[0], "uniform_bpvf_above": above[0],
                    "uniform_kg": kg_uniform, "kg_ratio": a["kg_error_percent"] / kg_uniform,
                    "uniform_encodes": tries,
                }
                rows.append(row)
                print("%s %s %g bpvf: allocation KG %.4f, uniform KG %.4f (Q %.3f), ratio %.3f" % (
                    seq, config_name(config), rate, row["allocation_kg"], kg_uniform, q_uniform, row["kg_ratio"]),
                    file=sys.stderr)
    path = os.path.join(results, "uniform_vs_allocation.csv")
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    return rows


def uniform_markdown(rows):
    rates = list(dict.fromkeys(r["target_bpvf"] for r in rows))
    out = [""]
    out.append("| sequence | profile | " + " | ".join(
        "@ %g bpvf: allocation / uniform KG %% (ratio)" % r if i == 0 else "@ %g bpvf" % r
        for i, r in enumerate(rates)) + " |")
    out.append("| --- | --- | " + " | ".join("---:" for _ in rates) + " |")
    for seq in dict.fromkeys(r["sequence"] for r in rows):
        for profile in dict.fromkeys(r["profile"] for r in rows):
            cells = []
            for rate in rates:
                r = next((r for r in rows if r["sequence"] == seq and r["profile"] == profile and
                          r["target_bpvf"] == rate), None)
                if r is None:
                    cells.append("")
                    continue
                cell = "%.4f / %.4f (%.3f)" % (r["allocation_kg"], r["uniform_kg"], r["kg_ratio"])
                if r["kg_ratio"] >= 1:
                    cell = "**" + cell + "**"
                cells.append(cell)
            out.append("| %s | %s | %s |" % (seq, profile, " | ".join(cells)))
    out.append("")
    for profile in dict.fromkeys(r["profile"] for r in rows):
        sel = [r for r in rows if r["profile"] == profile]
        wins = sum(r["kg_ratio"] < 1 for r in sel)
        geo = math.exp(sum(math.log(r["kg_ratio"]) for r in sel) / len(sel))
        out.append("- %s: the allocation has the lower KG error at %d of %d points; KG ratio allocation / uniform: "
                   "geometric mean %.3f, %.3f to %.3f." % (profile, wins, len(sel), geo,
                                                          min(r["kg_ratio"] for r in sel),
                                                          max(r["kg_ratio"] for r in sel)))
    return out


def replace_section(path, name, lines):
    with open(path) as f:
        text = f.read()
    begin, end = "<!-- %s:begin -->" % name, "<!-- %s:end -->" % name
    if begin not in text or end not in text:
        raise SystemExit("%s: no %s ... %s section" % (path, begin, end))
    head, rest = text.split(begin, 1)
    _, tail = rest.split(end, 1)
    with open(path, "w") as f:
        f.write(head + begin + "\n" + "\n".join(lines) + "\n" + end + tail)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("what", choices=["sweep", "uniform", "all"])
    p.add_argument("--build", default="build")
    p.add_argument("--data", default=os.environ.get("MESHSEQ_DATA_DIR", "../shared/data"))
    p.add_argument("--sequences", default=",".join(SEQUENCES))
    p.add_argument("--profiles", default=",".join(PROFILES))
    p.add_argument("--rates", default=",".join("%g" % r for r in UNIFORM_RATES), help="uniform: bpvf targets")
    p.add_argument("--configs", default="default,paper,paper:sequence",
                   help="uniform: PROFILE[:RATE_PLAN] of the allocations compared")
    p.add_argument("--results", default="bench/results")
    p.add_argument("--md", help="Markdown file whose rate / uniform sections are replaced")
    p.add_argument("--command", default="bench/rate_control.sh")
    a = p.parse_args()
    seqs, profiles = a.sequences.split(","), a.profiles.split(",")
    os.makedirs(a.results, exist_ok=True)
    enc_binary = os.path.join(a.build, "tools", "meshseq")
    with tempfile.TemporaryDirectory() as work:
        enc = Encoder(enc_binary, a.data, work)
        stamp = "Run: %s, commit %s, on %s." % (time.strftime("%Y-%m-%d"), commit(), machine())
        if a.what in ("sweep", "all"):
            start = time.time()
            rows = sweep(enc, seqs, profiles, a.results)
            lines = ["", "Command:", "", "    nice %s sweep" % a.command, "",
                     stamp + " %d encodes, %.0f min. All points: "
                     "[rate_control.csv](bench/results/rate_control.csv)." % (len(rows), (time.time() - start) / 60)]
            lines += sweep_markdown(rows)
            print("\n".join(lines))
            if a.md:
                replace_section(a.md, "rate", lines)
        if a.what in ("uniform", "all"):
            start, before = time.time(), enc.count
            rows = uniform(enc, seqs, a.configs.split(","), [float(r) for r in a.rates.split(",")], a.results)
            lines = ["", "Command:", "", "    nice %s uniform" % a.command, "",
                     stamp + " %d encodes, %.0f min. All points: [uniform_vs_allocation.csv]"
                     "(bench/results/uniform_vs_allocation.csv)." % (enc.count - before, (time.time() - start) / 60)]
            lines += uniform_markdown(rows)
            print("\n".join(lines))
            if a.md:
                replace_section(a.md, "uniform", lines)


if __name__ == "__main__":
    main()
