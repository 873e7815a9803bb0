#!/usr/bin/env python3
"""Rate-distortion benchmark of meshseq against the paper's baselines and the
tools users pick today. Run it through scripts/rd_benchmark.sh.

For every sequence and every coder it sweeps the coder's rate parameter,
runs each encode and decode as a child process (wall time, peak resident
memory from wait4), evaluates the decoded sequence with `meshseq eval`, and
writes:
  OUT/rd_points.csv       every point
  OUT/rd_<sequence>.png   KG error (log) against bpvf, one curve per coder
  MD (between <!-- rd:begin --> and <!-- rd:end -->)  the summary
Python standard library only; plots by gnuplot.
"""

import argparse
import csv
import datetime
import math
import os
import platform
import shlex
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BEGIN, END = "<!-- rd:begin -->", "<!-- rd:end -->"
KG_TARGETS = (0.1, 0.2, 0.5)

CSV_FIELDS = [
    "sequence", "vertices", "frames", "coder", "label", "param", "bytes", "bpvf",
    "connectivity_bpvf", "kg_error_percent", "psnr_db", "encode_seconds", "decode_seconds",
    "encode_mvfps", "decode_mvfps", "encode_peak_mib", "decode_peak_mib", "note", "run",
]

# meshseq configurations: (coder id, label, encode options).
MESHSEQ_CONFIGS = [
    ("meshseq-paper-gof32-n4", "meshseq paper, GOF 32, N=4", ["--profile", "paper", "--gof", "32", "--clusters", "4"]),
    ("meshseq-paper-gof32-n1", "meshseq paper, GOF 32, N=1", ["--profile", "paper", "--gof", "32", "--clusters", "1"]),
    ("meshseq-paper-gof32-nocomp", "meshseq paper, GOF 32, no compensation",
     ["--profile", "paper", "--gof", "32", "--no-compensation"]),
    ("meshseq-paper-whole-n4", "meshseq paper, whole sequence, N=4", ["--profile", "paper", "--gof", "0", "--clusters", "4"]),
    ("meshseq-default", "meshseq default (trajectory KLT)", ["--profile", "default"]),
    ("meshseq-default-lifting", "meshseq default, lifting (the 2ac5efe bitstream)",
     ["--profile", "default", "--transform", "lifting"]),
]
OTHER_CODERS = [
    ("meshseq-gltf-basis", "meshseq glTF basis"),
    ("tg", "TG static per frame"),
    ("pca", "PCA (Alexa-Mueller)"),
    ("draco", "Draco 1.5 per frame, level 7"),
    ("gltfpack", "gltfpack -cc (morph targets)"),
    ("xz", "xz -9e (raw float32)"),
    ("zstd", "zstd -19 (raw float32)"),
]
ALL_CODERS = [c[0] for c in MESHSEQ_CONFIGS] + [c[0] for c in OTHER_CODERS]
LABELS = {c[0]: c[1] for c in MESHSEQ_CONFIGS + [(a, b, None) for a, b in OTHER_CODERS]}
LOSSLESS = {"xz", "zstd"}
GLTF_BASIS = "meshseq-gltf-basis"


def sweeps(quick, frames):
    """Rate parameters per coder family."""
    if quick:
        return {
            "meshseq": [0.2, 1.0],
            "gltf-basis": [0.2, 1.0],
            "tg": [8, 12],
            "draco": [8, 12],
            "pca": [(2, 8), (4, 12)],
            "gltfpack": [10, 14],
        }
    ks = [k for k in (4, 8, 16, 24, 32, 48, 64, 96, 128, 192, 256) if k < frames]
    return {
        "meshseq": [0.05, 0.1, 0.2, 0.35, 0.5, 1.0],
        "gltf-basis": [0.05, 0.1, 0.2, 0.35, 0.5, 1.0],
        "tg": list(range(8, 17)),
        "draco": list(range(8, 17)),
        "pca": [(k, b) for k in ks for b in (8, 10, 12, 14)],
        "gltfpack": list(range(8, 17)),
    }


class Failure(Exception):
    pass


TIME = "/usr/bin/time"  # GNU time (Debian package "time", in scripts/deps.sh)


def run(argv, stdout=None, stdin=None, cwd=None):
    """Runs a child; returns (wall seconds, peak resident MiB). Raises Failure.

    The peak comes from GNU time (wait4's ru_maxrss of its child): a child
    forked from this Python process would carry Python's own resident set
    into ru_maxrss across exec, putting a ~17 MiB floor under every figure.
    """
    out = open(stdout, "wb") if stdout else subprocess.DEVNULL
    inp = open(stdin, "rb") if stdin else subprocess.DEVNULL
    fd, rss_file = tempfile.mkstemp(prefix="rd_rss_")
    os.close(fd)
    try:
        t0 = time.monotonic()
        p = subprocess.run([TIME, "-f", "%M", "-o", rss_file] + argv, stdout=out, stdin=inp,
                           stderr=subprocess.PIPE, cwd=cwd)
        seconds = time.monotonic() - t0
        with open(rss_file) as f:
            lines = [line for line in f.read().splitlines() if line.strip()]
    finally:
        os.remove(rss_file)
        if stdout:
            out.close()
        if stdin:
            inp.close()
    if p.returncode != 0:
        raise Failure("{} exited {}: {}".format(" ".join(shlex.quote(a) for a in argv), p.returncode,
                                                 p.stderr.decode(errors="replace").strip()[-600:]))
    return seconds, int(lines[-1]) / 1024.0


def run_json(argv):
    r = subprocess.run(argv, capture_output=True, text=True)
    if r.returncode != 0:
        raise Failure("{} exited {}: {}".format(" ".join(argv), r.returncode, r.stderr.strip()))
    import json
    return json.loads(r.stdout)


def read_json(path):
    import json
    with open(path) as f:
        return json.load(f)


class Sequence:
    def __init__(self, path, mesh, name):
        self.path, self.mesh, self.name = path, mesh, name
        self.frames = self.vertices = 0

    def mesh_args(self):
        return ["--mesh", self.mesh] if self.mesh else []


def default_sequences(data_dir):
    out = []
    for name in ("chicken", "cow", "horse-gallop", "samba"):
        pc2 = os.path.join(data_dir, name, name + ".pc2")
        if not os.path.exists(pc2):
            raise SystemExit("rd_benchmark: {} not found (give sequences on the command line or set "
                             "MESHSEQ_DATA_DIR)".format(pc2))
        out.append(Sequence(pc2, os.path.join(data_dir, name, name + ".obj"), name))
    return out


def parse_sequence(arg):
    path, _, mesh = arg.partition("=")
    stem = os.path.basename(os.path.normpath(path))
    name = stem.split("%")[0].rstrip("_-.") or stem
    name, ext = os.path.splitext(name)
    if not mesh and ext.lower() in (".pc2", ".mdd"):
        beside = os.path.splitext(path)[0] + ".obj"
        mesh = beside if os.path.exists(beside) else ""
    return Sequence(path, mesh, name or "sequence")


class Bench:
    def __init__(self, args):
        self.args = args
        self.build = args.build
        self.meshseq = os.path.join(self.build, "tools", "meshseq")
        self.baselines = os.path.join(self.build, "bench", "rd", "rd_baselines")
        self.rows = []
        self.notes = []  # skipped coders and failures, for the summary
        # Date and commit of this run, in every row: with --merge, rows of earlier
        # runs are kept and the tables mark them.
        # The commit at the start: a commit made while the benchmark runs is not
        # what it measured.
        self.date, self.commit = datetime.date.today().isoformat(), git_head()
        self.run = "{} {}".format(self.date, self.commit)

    def log(self, msg):
        print("rd_benchmark: " + msg, flush=True)

    def evaluate(self, seq, decoded):
        j = run_json([self.meshseq, "eval", "-i", seq.path] + seq.mesh_args() + ["-t", decoded, "--json"])
        kg = j["kg_error_percent"]
        return (kg if kg is not None else 0.0), j.get("psnr_db")

    def add_row(self, seq, coder, param, encoded, enc, dec, kg, psnr, conn_bytes=0, note="", nbytes=None):
        nbytes = os.path.getsize(encoded) if nbytes is None else nbytes
        vf = seq.vertices * seq.frames
        row = {
            "sequence": seq.name, "vertices": seq.vertices, "frames": seq.frames, "coder": coder,
            "label": LABELS.get(coder, coder), "param": param, "bytes": nbytes,
            "bpvf": "%.5f" % (8.0 * nbytes / vf), "connectivity_bpvf": "%.5f" % (8.0 * conn_bytes / vf),
            "kg_error_percent": "%.6g" % kg, "psnr_db": "" if psnr is None else "%.3f" % psnr,
            "encode_seconds": "%.4f" % enc[0], "decode_seconds": "%.4f" % dec[0],
            "encode_mvfps": "%.4f" % (vf / enc[0] / 1e6), "decode_mvfps": "%.4f" % (vf / dec[0] / 1e6),
            "encode_peak_mib": "%.1f" % enc[1], "decode_peak_mib": "%.1f" % dec[1], "note": note,
            "run": self.run,
        }
        self.rows.append(row)
        self.log("{} {} {}: {} bpvf, KG {} %".format(seq.name, coder, param, row["bpvf"], row["kg_error_percent"]))

    # --- coders -----------------------------------------------------------

    def run_meshseq(self, seq, coder, options, targets, work):
        for kg in targets:
            base = os.path.join(work, "{}_kg{}".format(coder, kg))
            report = base + ".json"
            enc = run([self.meshseq, "encode", "-i", seq.path] + seq.mesh_args() +
                      ["-o", base + ".msq", "--kg", str(kg)] + options + ["-r", report, "-y"])
            dec = run([self.meshseq, "decode", "-i", base + ".msq", "-o", base + ".pc2", "-y"])
            kg_got, psnr = self.evaluate(seq, base + ".pc2")
            bits = read_json(report).get("bits", {})
            conn = (bits.get("connectivity", 0) + bits.get("permutation", 0)) / 8.0
            self.add_row(seq, coder, "kg={}".format(kg), base + ".msq", enc, dec, kg_got, psnr, conn_bytes=conn)

    def run_gltf_basis(self, seq, targets, work):
        """`meshseq encode -o X.glb --kg E` (--gltf-compression meshopt, the default); decoded as a viewer plays it
        by meshseq's glTF reader (`convert` to PC2): every frame at its time, LINEAR weights interpolated."""
        for kg in targets:
            base = os.path.join(work, "gltf_basis_kg{}".format(kg))
            enc = run([self.meshseq, "encode", "-i", seq.path] + seq.mesh_args() +
                      ["-o", base + ".glb", "--kg", str(kg), "-r", base + ".json", "-y"])
            dec = run([self.meshseq, "convert", "-i", base + ".glb", "-o", base + ".pc2", "-y"])
            kg_got, psnr = self.evaluate(seq, base + ".pc2")
            r = read_json(base + ".json")
            targets_n = sum(g["targets"] for g in r["ranges"])
            self.add_row(seq, GLTF_BASIS, "kg={}".format(kg), base + ".glb", enc, dec, kg_got, psnr,
                         note="{} morph targets in {} range(s), meshopt".format(targets_n, len(r["ranges"])))

    def run_baseline(self, seq, coder, points, work):
        for point in points:
            if coder == "tg":
                param, opts = "bits={}".format(point), ["--bits", str(point), "--connectivity", self.args.connectivity]
            elif coder == "pca":
                param = "k={} bits={}".format(*point)
                opts = ["--components", str(point[0]), "--bits", str(point[1]), "--connectivity",
                        self.args.connectivity]
            else:
                param, opts = "qp={}".format(point), ["--qp", str(point), "--level", "7"]
            base = os.path.join(work, "{}_{}".format(coder, param.replace(" ", "_").replace("=", "")))
            report = base + ".json"
            enc = run([self.baselines, coder, "encode", "-i", seq.path] + seq.mesh_args() +
                      ["-o", base + ".bin", "-r", report] + opts)
            if coder == "draco":  # the uncounted second pass: the correspondence
                run([self.baselines, "draco", "ids", "-i", seq.path] + seq.mesh_args() +
                    ["-o", base + ".bin.ids"] + opts)
            dec = run([self.baselines, coder, "decode", "-i", base + ".bin", "-o", base + ".pc2"])
            kg, psnr = self.evaluate(seq, base + ".pc2")
            r = read_json(report)
            note = "connectivity: " + r["connectivity_method"]
            self.add_row(seq, coder, param, base + ".bin", enc, dec, kg, psnr,
                         conn_bytes=r["connectivity_bytes"], note=note)

    def run_lossless(self, seq, coder, work):
        raw = os.path.join(work, "raw.f32")
        if not os.path.exists(raw):
            run([self.baselines, "raw", "-i", seq.path] + seq.mesh_args() + ["-o", raw])
        if coder == "xz":
            comp, decomp, ext = ["xz", "-9e", "-T1", "-c"], ["xz", "-d", "-c"], ".xz"
        else:
            comp, decomp, ext = ["zstd", "-19", "-T1", "-c", "-q"], ["zstd", "-d", "-c", "-q"], ".zst"
        packed, back = raw + ext, raw + ext + ".out"
        enc = run(comp, stdin=raw, stdout=packed)
        dec = run(decomp, stdin=packed, stdout=back)
        with open(raw, "rb") as a, open(back, "rb") as b:
            if a.read() != b.read():
                raise Failure("{} did not round-trip {}".format(coder, raw))
        os.remove(back)
        self.add_row(seq, coder, "lossless", packed, enc, dec, 0.0, None, note="rate only (lossless)")

    def gltfpack_available(self):
        """gltfpack (npm, WASM) needs node and npm; genuinely optional."""
        node_dir = os.path.join(ROOT, "bench", "rd", "node")
        cli = os.path.join(node_dir, "node_modules", "gltfpack", "cli.js")
        if shutil.which("node") is None or shutil.which("npm") is None:
            return None, "gltfpack skipped: node/npm not found"
        if not os.path.exists(cli) or not os.path.exists(os.path.join(node_dir, "node_modules", "meshoptimizer")):
            try:
                run(["npm", "ci", "--no-audit", "--no-fund", "--silent"], cwd=node_dir)
            except Failure as e:
                return None, "gltfpack skipped: npm ci failed ({})".format(str(e)[-200:])
        return node_dir, None

    def run_gltfpack(self, seq, points, work, node_dir):
        glb = os.path.join(work, "input.glb")
        tagged = os.path.join(work, "input_ids.glb")
        tool = os.path.join(ROOT, "bench", "rd", "gltfpack_tool.mjs")
        if not os.path.exists(glb):
            run([self.meshseq, "convert", "-i", seq.path] + seq.mesh_args() + ["-o", glb, "-y"])
            run(["node", tool, "add-ids", glb, tagged])
        cli = os.path.join(node_dir, "node_modules", "gltfpack", "cli.js")
        for vp in points:
            base = os.path.join(work, "gltfpack_vp{}".format(vp))
            # -af 0: no resampling (one key per frame stays one key per frame);
            # -kn -km: keep the named node and mesh meshseq writes.
            opts = ["-cc", "-vp", str(vp), "-af", "0", "-kn", "-km"]
            enc = run(["node", cli, "-i", glb, "-o", base + ".glb"] + opts)
            # The uncounted second pass: the same with a vertex-id attribute.
            run(["node", cli, "-i", tagged, "-o", base + "_ids.glb"] + opts + ["-kv", "-vtf", "-vt", "16"])
            run(["node", tool, "ids", base + ".glb", base + "_ids.glb", base + ".ids"])
            dec = run(["node", tool, "decode", base + ".glb", base + ".pc2", base + ".ids"])
            kg, psnr = self.evaluate(seq, base + ".pc2")
            self.add_row(seq, "gltfpack", "vp={}".format(vp), base + ".glb", enc, dec, kg, psnr,
                         note="gltfpack 1.3.0 (npm); decoded by bench/rd/gltfpack_tool.mjs")

    # --- driver -----------------------------------------------------------

    def run_sequence(self, seq, coders):
        info = run_json([self.meshseq, "info", "-i", seq.path] + seq.mesh_args() + ["--json"])
        seq.frames, seq.vertices = info["frames"], info["vertices"]
        work = os.path.join(self.args.work, seq.name)
        os.makedirs(work, exist_ok=True)
        sw = sweeps(self.args.quick, seq.frames)
        for coder in coders:
            self.log("{}: {} ({} vertices, {} frames)".format(seq.name, coder, seq.vertices, seq.frames))
            try:
                if coder == GLTF_BASIS:
                    self.run_gltf_basis(seq, sw["gltf-basis"], work)
                elif coder.startswith("meshseq"):
                    options = next(c[2] for c in MESHSEQ_CONFIGS if c[0] == coder)
                    self.run_meshseq(seq, coder, options, sw["meshseq"], work)
                elif coder in ("tg", "pca", "draco"):
                    self.run_baseline(seq, coder, sw[coder], work)
                elif coder in LOSSLESS:
                    self.run_lossless(seq, coder, work)
                elif coder == "gltfpack":
                    node_dir, why = self.gltfpack_available()
                    if node_dir is None:
                        self.log(why)
                        self.notes.append(why)
                        continue
                    self.run_gltfpack(seq, sw["gltfpack"], work, node_dir)
            except Failure as e:
                msg = "{} on {} failed: {}".format(coder, seq.name, e)
                self.log(msg)
                self.notes.append(msg)
                if self.args.strict:
                    raise SystemExit(1)
        if not self.args.keep_work:
            shutil.rmtree(work, ignore_errors=True)


# --- analysis -----------------------------------------------------------------

def front(points):
    """Lower envelope: (bpvf, kg) points with no cheaper point of lower error."""
    pts = sorted(points)
    out, best = [], math.inf
    for bpvf, kg in pts:
        if kg < best:
            out.append((bpvf, kg))
            best = kg
    return out


def bpvf_at(curve, target):
    """Linear in (log KG, bpvf) between the bracketing points; None if not bracketed."""
    for (b0, k0), (b1, k1) in zip(curve, curve[1:]):
        if k0 >= target >= k1 and k0 > 0 and k1 > 0:
            if k0 == k1:
                return b0
            t = (math.log(k0) - math.log(target)) / (math.log(k0) - math.log(k1))
            return b0 + t * (b1 - b0)
    for b, k in curve:
        if k == target:
            return b
    return None


def fmt(x, digits=2):
    return "n/a" if x is None else "{:.{}f}".format(x, digits)


def summarise(rows):
    """{sequence: {coder: dict(curve, at, enc, dec, mem...)}} in first-seen order."""
    out = {}
    for r in rows:
        s = out.setdefault(r["sequence"], {"vertices": r["vertices"], "frames": r["frames"], "coders": {}})
        s["coders"].setdefault(r["coder"], []).append(r)
    for s in out.values():
        for coder, rs in list(s["coders"].items()):
            pts = [(float(r["bpvf"]), float(r["kg_error_percent"])) for r in rs]
            curve = front(pts) if coder not in LOSSLESS else []
            s["coders"][coder] = {
                "rows": rs,
                "curve": curve,
                "at": {t: bpvf_at(curve, t) for t in KG_TARGETS},
                "bpvf": float(rs[0]["bpvf"]),
                "enc": statistics.median(float(r["encode_mvfps"]) for r in rs),
                "dec": statistics.median(float(r["decode_mvfps"]) for r in rs),
                "enc_mem": max(float(r["encode_peak_mib"]) for r in rs),
                "dec_mem": max(float(r["decode_peak_mib"]) for r in rs),
                "conn": statistics.median(float(r["connectivity_bpvf"]) for r in rs),
                "note": rs[0]["note"],
                "run": rs[0].get("run") or "an earlier run",
            }
    return out


def plot(summary, out_dir, work):
    """One PNG per sequence (gnuplot); returns {sequence: png path}."""
    pngs = {}
    if shutil.which("gnuplot") is None:
        raise SystemExit("rd_benchmark: gnuplot not found (scripts/deps.sh installs gnuplot-nox)")
    for name, s in summary.items():
        series = []
        for coder, c in s["coders"].items():
            if not c["curve"]:
                continue
            dat = os.path.join(work, "plot_{}_{}.dat".format(name, coder))
            with open(dat, "w") as f:
                for b, k in c["curve"]:
                    f.write("{} {}\n".format(b, k))
            series.append((dat, LABELS.get(coder, coder), coder))
        if not series:
            continue
        png = os.path.join(out_dir, "rd_{}.png".format(name))
        # One fixed colour and point type per coder (gnuplot's cycle repeats after 8).
        colours = {"meshseq-paper-gof32-n4": "#9400d3", "meshseq-paper-gof32-n1": "#009e73",
                   "meshseq-paper-gof32-nocomp": "#56b4e9", "meshseq-paper-whole-n4": "#e69f00",
                   "meshseq-default": "#d4c800", "meshseq-default-lifting": "#808000", "tg": "#0072b2", "pca": "#e51e10", "draco": "#000000",
                   "gltfpack": "#a0522d", GLTF_BASIS: "#ff1493"}
        styles = {coder: "lc rgb '{}' pt {} lw {}".format(colour, i + 1, 3 if coder == "meshseq-default" else 1.5)
                  for i, (coder, colour) in enumerate(colours.items())}
        # Right panel: the region of the best coders (up to 1.5 x the largest
        # rate meshseq needs), where the full range squeezes their curves.
        meshseq_max = [b for coder, c in s["coders"].items() if coder.startswith("meshseq") for b, _ in c["curve"]]
        zoom = 1.5 * max(meshseq_max) if meshseq_max else None

        def plot_cmd(with_key):
            return "plot " + ", ".join("'{}' using 1:2 with linespoints {} title '{}'".format(
                dat, styles.get(coder, "lw 1.5"), label.replace("'", "") if with_key else "")
                for dat, label, coder in series)
        script = [
            "set terminal pngcairo size 1400,650 font 'sans,10'",
            "set output '{}'".format(png),
            "set multiplot layout 1,2 title '{}: {} vertices, {} frames'".format(name, s["vertices"], s["frames"]),
            "set xlabel 'bits per vertex per frame (bpvf)'",
            "set ylabel 'KG error (%)'",
            "set logscale y", "set grid", "set key top right",
            "set title 'all coders'", "set xrange [0:*]",
            plot_cmd(True),
        ]
        if zoom:
            script += ["set title 'zoom: 0 to {:.0f} bpvf, KG 0.02 to 2 %'".format(zoom),
                       "set xrange [0:{}]".format(zoom), "set yrange [0.02:2]", "unset key", plot_cmd(False)]
        script += ["unset multiplot", ""]
        script = "\n".join(script)
        sp = os.path.join(work, "plot_{}.gp".format(name))
        with open(sp, "w") as f:
            f.write(script)
        run(["gnuplot", sp])
        pngs[name] = png
    return pngs


def claims(summary):
    """The paper's claims checked on chicken (figures 4-6)."""
    s = summary.get("chicken")
    if s is None:
        return ["(chicken was not in this run: the paper's claims are checked on it)"]
    c = dict(s["coders"])
    if "tg" in c:
        # TG without its per-frame connectivity: the geometry coder alone, so
        # the verdict does not rest on the connectivity coder in use.
        geo = front([(float(r["bpvf"]) - float(r["connectivity_bpvf"]), float(r["kg_error_percent"]))
                     for r in c["tg"]["rows"]])
        c["tg-geometry"] = {"at": {t: bpvf_at(geo, t) for t in KG_TARGETS}}

    def compare(a, b, what):
        if a not in c or b not in c:
            return "- {}: not measured in this run.".format(what)
        parts, verdicts = [], []
        for t in KG_TARGETS:
            x, y = c[a]["at"][t], c[b]["at"][t]
            if x is None or y is None:
                parts.append("KG {} %: n/a".format(t))
                continue
            change = 100.0 * (x - y) / y
            # Within 1 % of each other is a tie: below the sweep's precision.
            verdicts.append("better" if change < -1.0 else "worse" if change > 1.0 else "tie")
            parts.append("KG {} %: {:.2f} vs {:.2f} bpvf ({:+.1f} %)".format(t, x, y, change))
        if not verdicts:
            verdict = "n/a"
        elif all(v == "better" for v in verdicts):
            verdict = "holds"
        elif all(v == "worse" for v in verdicts):
            verdict = "does not hold"
        elif "worse" not in verdicts:
            verdict = "holds only marginally" if "better" in verdicts else "no measurable difference (within 1 %)"
        else:
            verdict = "mixed"
        return "- {}: **{}**. {}.".format(what, verdict, "; ".join(parts))

    return [
        compare("meshseq-paper-gof32-n4", "meshseq-paper-gof32-nocomp",
                "With compensation beats without at GOF 32 (N=4 vs no compensation)"),
        compare("meshseq-paper-gof32-n1", "meshseq-paper-gof32-nocomp",
                "With compensation beats without at GOF 32 (N=1 vs no compensation)"),
        compare("meshseq-paper-gof32-n4", "meshseq-paper-gof32-n1", "N=4 beats N=1 (GOF 32)"),
        compare("meshseq-paper-whole-n4", "meshseq-paper-gof32-n4", "The whole sequence beats GOF 32 (N=4)"),
        compare("meshseq-paper-gof32-n4", "tg", "The proposed coder (paper, GOF 32, N=4) beats TG"),
        compare("meshseq-paper-gof32-n4", "tg-geometry",
                "The proposed coder (paper, GOF 32, N=4) beats TG, not counting TG's per-frame connectivity"),
        compare("meshseq-paper-gof32-n4", "pca", "The proposed coder (paper, GOF 32, N=4) beats PCA"),
        compare("meshseq-default", "pca", "meshseq default beats PCA"),
        compare("meshseq-default", "draco", "meshseq default beats Draco per frame"),
    ]


def machine():
    cpu = "unknown CPU"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    mem = ""
    try:
        with open("/proc/meminfo") as f:
            kb = int(f.readline().split()[1])
            mem = ", {:.0f} GiB".format(kb / 1024 / 1024)
    except (OSError, ValueError, IndexError):
        pass
    return "{} cores ({}){}, {} {}".format(os.cpu_count(), cpu, mem, platform.system(), platform.release())


def git_head():
    r = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    return r.stdout.strip() or "unknown"


def klt_against_lifting(summary):
    """The trajectory KLT (the default profile) against the default profile's lifting (the
    bitstream of commit 2ac5efe) at KG 0.1, 0.15, 0.5 %, and against Draco per frame at 0.15 %."""
    klt, lifting, draco = "meshseq-default", "meshseq-default-lifting", "draco"
    targets = (0.1, 0.15, 0.5)
    L = ["| sequence | KLT bpvf @ 0.1 / 0.15 / 0.5 % | lifting bpvf @ 0.1 / 0.15 / 0.5 % | lifting / KLT "
         "| Draco / KLT @ 0.15 % |", "| --- | --- | --- | --- | ---: |"]
    ratios, draco_ratios = [], []
    for name, s in summary.items():
        c = s["coders"]
        if klt not in c or lifting not in c:
            continue
        k = [bpvf_at(c[klt]["curve"], t) for t in targets]
        li = [bpvf_at(c[lifting]["curve"], t) for t in targets]
        r = [x / y if x is not None and y else None for x, y in zip(li, k)]
        ratios += [x for x in r if x is not None]
        d15 = bpvf_at(c[draco]["curve"], 0.15) if draco in c else None
        dr = d15 / k[1] if d15 and k[1] else None
        if dr is not None:
            draco_ratios.append(dr)
        L.append("| {} | {} | {} | {} | {} |".format(
            name, " / ".join(fmt(x, 3) for x in k), " / ".join(fmt(x, 3) for x in li),
            " / ".join(fmt(x) + "x" if x else "n/a" for x in r), fmt(dr) + "x" if dr else "n/a"))
    L.append("")
    if ratios:
        L.append("Average: the lifting needs {:.2f}x the bits of the KLT over every sequence and error (least "
                 "{:.2f}x; targets 1.5x and 1.15x); Draco per frame needs {}x at KG 0.15 % (target 7x).".format(
                     statistics.mean(ratios), min(ratios),
                     fmt(statistics.mean(draco_ratios)) if draco_ratios else "n/a"))
    return L


def beyond_paper(summary):
    """Issue 8's targets: the default profile against --profile paper (GOF 32, N=4) at KG 0.1,
    0.2, 0.5 % and against Draco per frame at KG 0.15 %, per sequence and on average."""
    paper, default, draco = "meshseq-paper-gof32-n4", "meshseq-default", "draco"
    L = ["| sequence | default bpvf @ 0.1 / 0.2 / 0.5 % | paper bpvf @ 0.1 / 0.2 / 0.5 % | paper / default "
         "| default @ 0.15 % | Draco @ 0.15 % | Draco / default |",
         "| --- | --- | --- | ---: | ---: | ---: | ---: |"]
    paper_ratios, draco_ratios = [], []
    for name, s in summary.items():
        c = s["coders"]
        if default not in c:
            continue
        d = [c[default]["at"][t] for t in KG_TARGETS]
        d15 = bpvf_at(c[default]["curve"], 0.15)
        p_at = [c[paper]["at"][t] for t in KG_TARGETS] if paper in c else [None] * len(KG_TARGETS)
        pairs = [(x, y) for x, y in zip(p_at, d) if x is not None and y is not None]
        ratio = statistics.mean(x / y for x, y in pairs) if pairs else None
        if ratio is not None:
            paper_ratios.append(ratio)
        dr15 = bpvf_at(c[draco]["curve"], 0.15) if draco in c else None
        dratio = dr15 / d15 if dr15 is not None and d15 else None
        if dratio is not None:
            draco_ratios.append(dratio)
        L.append("| {} | {} | {} | {} | {} | {} | {} |".format(
            name, " / ".join(fmt(x) for x in d), " / ".join(fmt(x) for x in p_at),
            fmt(ratio) + "x" if ratio else "n/a", fmt(d15), fmt(dr15), fmt(dratio) + "x" if dratio else "n/a"))
    L.append("")
    if paper_ratios:
        L.append("Average over the sequences: the paper's coder needs {:.2f}x the bits of the default profile "
                 "(mean over the three KG errors of each sequence; target 2.5x); Draco per frame needs {}x "
                 "at KG 0.15 % (target 3x).".format(statistics.mean(paper_ratios),
                                                     fmt(statistics.mean(draco_ratios)) if draco_ratios else "n/a"))
    return L


def gltf_basis_comparison(summary):
    """The glTF basis against gltfpack -cc on one morph target per frame and against the .msq default
    profile, bpvf at KG 0.1 / 0.2 / 0.5 % per sequence, and the mean ratios."""
    basis, pack, msq = GLTF_BASIS, "gltfpack", "meshseq-default"
    L = ["| sequence | glTF basis bpvf @ 0.1 / 0.2 / 0.5 % | gltfpack -cc | gltfpack / basis | .msq default "
         "| basis / .msq |", "| --- | --- | --- | --- | --- | --- |"]
    pack_ratios, msq_ratios = [], []
    for name, s in summary.items():
        c = s["coders"]
        if basis not in c:
            continue
        b = [c[basis]["at"][t] for t in KG_TARGETS]
        p = [c[pack]["at"][t] for t in KG_TARGETS] if pack in c else [None] * len(KG_TARGETS)
        m = [c[msq]["at"][t] for t in KG_TARGETS] if msq in c else [None] * len(KG_TARGETS)
        pr = [x / y for x, y in zip(p, b) if x is not None and y]
        mr = [y / x for x, y in zip(m, b) if x and y is not None]
        pack_ratios += pr
        msq_ratios += mr
        L.append("| {} | {} | {} | {} | {} | {} |".format(
            name, " / ".join(fmt(x) for x in b), " / ".join(fmt(x) for x in p),
            " / ".join("{:.2f}x".format(x) for x in pr) or "n/a", " / ".join(fmt(x) for x in m),
            " / ".join("{:.2f}x".format(x) for x in mr) or "n/a"))
    L.append("")
    if pack_ratios:
        L.append("On average over the sequences and the three errors gltfpack needs {:.2f}x the bits of the glTF "
                 "basis (target 3x; smallest {:.2f}x); the glTF basis needs {}x those of the .msq default profile "
                 "(what a standard container costs).".format(
                     statistics.mean(pack_ratios), min(pack_ratios),
                     fmt(statistics.mean(msq_ratios)) if msq_ratios else "n/a"))
    return L


def markdown(summary, pngs, md_path, csv_path, meta):
    md_dir = os.path.dirname(os.path.abspath(md_path))
    rel = lambda p: os.path.relpath(os.path.abspath(p), md_dir)
    L = ["## Rate-distortion against the paper's baselines and today's tools", ""]
    L += ["Generated by `scripts/rd_benchmark.sh` (do not edit by hand; bench/rd/README.md describes the coders).",
          "", "Command:", "", "    " + meta["command"], "",
          "Run: {}, commit {}, {:.0f} min, on {}. All points: [{}]({}).".format(
              meta["date"], meta["commit"], meta["seconds"] / 60.0, meta["machine"], os.path.basename(csv_path),
              rel(csv_path)), ""]
    this_run = "{} {}".format(meta["date"], meta["commit"])
    older = sorted({c["run"] for s in summary.values() for c in s["coders"].values() if c["run"] != this_run})
    if older:
        L += ["Rows marked * were kept from an earlier run (`--merge`: {}). Their rates are that run's; their "
              "speed and memory, measured on another build in another hour, are not shown. "
              "`bench/regenerate.sh` reruns every coder at one commit.".format(", ".join(older)), ""]
    L += ["bpvf at a KG error is interpolated on each coder's curve (the lower envelope of its points), linear in "
          "(log KG, bpvf) between the bracketing points; n/a when the sweep does not bracket it. Throughput is "
          "the median over the coder's points of vertices x frames / wall seconds of the encode or decode process "
          "(reading the input and writing the output included), in million vertex-frames per second; memory "
          "is the largest peak resident set (wait4 ru_maxrss) over the points. The machine is shared: times "
          "are indicative.", ""]
    for name, s in summary.items():
        L += ["### {} ({} vertices, {} frames)".format(name, s["vertices"], s["frames"]), ""]
        if name in pngs:
            L += ["![{}]({})".format(name, rel(pngs[name])), ""]
        L += ["| coder | bpvf @ KG 0.1 % | @ 0.2 % | @ 0.5 % | connectivity bpvf | encode Mvf/s | decode Mvf/s "
              "| encode peak MiB | decode peak MiB |",
              "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
        for coder, c in s["coders"].items():
            if coder in LOSSLESS:
                at = ["{:.2f} (lossless)".format(c["bpvf"]), "", ""]
            else:
                at = [fmt(c["at"][t]) for t in KG_TARGETS]
            if c["run"] == this_run:
                cells = [LABELS.get(coder, coder)] + at + [
                    "{:.2f}".format(c["conn"]), "{:.2f}".format(c["enc"]), "{:.2f}".format(c["dec"]),
                    "{:.0f}".format(c["enc_mem"]), "{:.0f}".format(c["dec_mem"])]
            else:
                cells = [LABELS.get(coder, coder) + " *"] + at + ["{:.2f}".format(c["conn"]), "", "", "", ""]
            L.append("| " + " | ".join(cells) + " |")
        L.append("")
    L += ["### The paper's claims on chicken (figures 4-6)", ""] + claims(summary) + [""]
    L += ["### The default profile against the paper's coder and Draco", ""] + beyond_paper(summary) + [""]
    L += ["### The trajectory KLT against the lifting", ""] + klt_against_lifting(summary) + [""]
    if any(GLTF_BASIS in s["coders"] for s in summary.values()):
        L += ["### The glTF basis against gltfpack and the .msq default profile", ""]
        L += gltf_basis_comparison(summary) + [""]
    conn = sorted({c["note"] for s in summary.values() for k, c in s["coders"].items() if k in ("tg", "pca")})
    if conn:
        L += ["Connectivity coder of the TG and PCA baselines: " + ", ".join(c.split(": ")[-1] for c in conn) +
              " (the `connectivity bpvf` column: TG sends it with every frame, as a static coder must).", ""]
    if meta["notes"]:
        L += ["Not measured in this run:", ""] + ["- " + n for n in meta["notes"]] + [""]
    notes_md = os.path.join(ROOT, "bench", "rd", "NOTES.md")
    if os.path.exists(notes_md) and os.path.abspath(md_path) == os.path.join(ROOT, "BENCHMARKS.md"):
        with open(notes_md) as f:
            L += [f.read().strip(), ""]
    section = "\n".join(L)

    text = ""
    if os.path.exists(md_path):
        with open(md_path) as f:
            text = f.read()
    if BEGIN in text and END in text:
        head, rest = text.split(BEGIN, 1)
        _, tail = rest.split(END, 1)
        text = head + BEGIN + "\n" + section + END + tail
    else:
        text = BEGIN + "\n" + section + END + "\n"
    with open(md_path, "w") as f:
        f.write(text)


def write_csv(path, rows):
    tmp = path + ".tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CSV_FIELDS)
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, path)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sequences", nargs="*", metavar="INPUT[=MESH.obj]",
                    help="sequences in any format meshseq reads (default: the four of ../shared/data); a "
                         ".pc2/.mdd takes its faces from =MESH.obj or the .obj of the same name beside it")
    ap.add_argument("--out", default=os.path.join(ROOT, "bench", "results"), help="folder of the CSV and plots")
    ap.add_argument("--md", default=os.path.join(ROOT, "BENCHMARKS.md"),
                    help="Markdown file whose rd section is regenerated (created if absent)")
    ap.add_argument("--work", default=os.path.join(ROOT, "build", "rd-work"), help="folder for temporary files")
    ap.add_argument("--build", default=os.path.join(ROOT, "build"), help="build folder (meshseq, rd_baselines)")
    ap.add_argument("--coders", default=",".join(ALL_CODERS), help="comma-separated subset of: " + ", ".join(ALL_CODERS))
    ap.add_argument("--quick", action="store_true", help="two points per coder (for the test)")
    ap.add_argument("--merge", action="store_true",
                    help="keep the CSV's rows of other coders/sequences and replace only those run now")
    ap.add_argument("--connectivity", default="auto", help="connectivity method of TG and PCA: auto, tg, index-delta")
    ap.add_argument("--strict", action="store_true", help="stop at the first failing coder")
    ap.add_argument("--keep-work", action="store_true", help="keep the encoded and decoded files")
    ap.add_argument("--summary-only", action="store_true",
                    help="measure nothing: redo the plots and the Markdown from OUT/rd_points.csv and OUT/rd_run.json")
    args = ap.parse_args()

    coders = [c for c in args.coders.split(",") if c]
    unknown = [c for c in coders if c not in ALL_CODERS]
    if unknown:
        ap.error("unknown coders: " + ", ".join(unknown))
    for tool in ("meshseq", "rd_baselines"):
        path = os.path.join(args.build, "tools" if tool == "meshseq" else "bench/rd", tool)
        if not os.access(path, os.X_OK):
            raise SystemExit("rd_benchmark: {} not built ({}): run scripts/build.sh".format(tool, path))
    data_dir = os.environ.get("MESHSEQ_DATA_DIR", os.path.join(os.path.dirname(ROOT), "shared", "data"))
    seqs = [parse_sequence(s) for s in args.sequences] if args.sequences else default_sequences(data_dir)
    os.makedirs(args.out, exist_ok=True)
    os.makedirs(args.work, exist_ok=True)
    csv_path = os.path.join(args.out, "rd_points.csv")
    t0 = time.monotonic()

    import json
    meta_path = os.path.join(args.out, "rd_run.json")
    if args.summary_only:
        with open(csv_path) as f:
            rows = list(csv.DictReader(f))
        with open(meta_path) as f:
            meta = json.load(f)
        finish(rows, meta, args, csv_path)
        return 0
    bench = Bench(args)
    kept = []
    if args.merge and os.path.exists(csv_path):
        with open(csv_path) as f:
            names = {s.name for s in seqs}
            kept = [r for r in csv.DictReader(f) if not (r["sequence"] in names and r["coder"] in coders)]
    for seq in seqs:
        bench.run_sequence(seq, coders)
        write_csv(csv_path, kept + bench.rows)
    rows = kept + bench.rows
    if not rows:
        raise SystemExit("rd_benchmark: no point was measured")
    command = os.environ.get("RD_BENCHMARK_COMMAND") or " ".join(shlex.quote(a) for a in sys.argv)
    if os.nice(0) > 0 and not command.startswith("nice "):
        command = "nice " + command
    meta = {"command": command, "date": bench.date, "commit": bench.commit,
            "seconds": time.monotonic() - t0, "machine": machine(), "notes": bench.notes,
            "merged": bool(kept)}
    with open(meta_path, "w") as f:
        json.dump(meta, f, indent=2)
        f.write("\n")
    finish(rows, meta, args, csv_path)
    bench.log("wrote {}, {}".format(csv_path, args.md))
    return 1 if (bench.notes and args.strict) else 0


def finish(rows, meta, args, csv_path):
    order = {c: i for i, c in enumerate(ALL_CODERS)}
    seq_order = {}
    for r in rows:
        seq_order.setdefault(r["sequence"], len(seq_order))
    rows.sort(key=lambda r: (seq_order[r["sequence"]], order.get(r["coder"], 99)))
    write_csv(csv_path, rows)
    summary = summarise(rows)
    pngs = plot(summary, args.out, args.work)
    markdown(summary, pngs, args.md, csv_path, meta)


if __name__ == "__main__":
    sys.exit(main())
