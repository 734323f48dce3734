#!/usr/bin/env python3
# SPDX-FileCopyrightText: 2026 The mcw authors
# SPDX-License-Identifier: Apache-2.0
"""Writes the benchmark report (Markdown) and its plots (PNG via gnuplot)
from the CSV files scripts/bench produced. Standard library only."""
import argparse
import csv
import datetime
import json
import math
import os
import platform
import subprocess
from collections import defaultdict

# The issue's per-frame Draco figures (draco_encoder -cl 10, bpvf at KG 0.1 / 0.5).
DRACO_REFERENCE = {"cow": (17.95, 11.18), "horse-gallop": (13.02, 8.48), "samba": (15.88, 9.69)}


def read(path):
    if not os.path.exists(path):
        return []
    with open(path) as f:
        return list(csv.DictReader(f))


def curve_of(row):
    """The curve a rate-distortion row belongs to."""
    coder, setting = row["coder"], row["setting"]
    if coder == "draco":
        return "draco-" + setting.split("_")[0]
    return coder


def interpolate(points, kg):
    """bpvf at KG `kg` by log-log interpolation between bracketing points."""
    pts = sorted((float(p["kg"]), float(p["bpvf"])) for p in points if float(p["kg"]) > 0)
    for (k0, b0), (k1, b1) in zip(pts, pts[1:]):
        if k0 <= kg <= k1:
            if k1 == k0:
                return b0
            t = (math.log(kg) - math.log(k0)) / (math.log(k1) - math.log(k0))
            return math.exp(math.log(b0) + t * (math.log(b1) - math.log(b0)))
    for k, b in pts:
        if abs(k - kg) <= 0.02 * kg:
            return b
    return None


def fmt(x, digits=2):
    return "n/a" if x is None else f"{x:.{digits}f}"


def machine():
    model = "unknown CPU"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = ""
    try:
        for line in open("/proc/meminfo"):
            if line.startswith("MemTotal"):
                mem = f", {int(line.split()[1]) / 1024 / 1024:.0f} GiB"
                break
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores{mem}, {platform.system()} {platform.release()}"


def plot(results, name, rows, geometry):
    by = defaultdict(list)
    for r in rows:
        by[curve_of(r)].append(r)
    key = "bpvf_geometry" if geometry else "bpvf"
    data = os.path.join(results, f"rd-{name}{'-geometry' if geometry else ''}.dat")
    png = os.path.join(results, f"rd-{name}{'-geometry' if geometry else ''}.png")
    order = sorted(by, key=lambda c: (not c.startswith("mcw"), c))
    with open(data, "w") as f:
        for c in order:
            f.write(f'"{c}"\n')
            for r in sorted(by[c], key=lambda r: float(r[key])):
                f.write(f"{float(r[key])} {float(r['kg'])}\n")
            f.write("\n\n")
    what = "geometry" if geometry else "total (whole file)"
    script = f"""set terminal pngcairo size 960,640 font ',11'
set output '{png}'
set title '{name}: KG error against {what} bits per vertex per frame'
set xlabel 'bits per vertex per frame ({what})'
set ylabel 'KG error (%)'
set logscale xy
set grid
set key outside right
plot for [i=0:{len(order) - 1}] '{data}' index i using 1:2 with linespoints title columnheader(1)
"""
    try:
        subprocess.run(["gnuplot"], input=script, text=True, check=True, capture_output=True)
        return os.path.basename(png)
    except (OSError, subprocess.CalledProcessError) as e:
        print(f"gnuplot failed for {name}: {e}")
        return None


def read_kernels(results):
    """Google Benchmark's JSON (kernels.json), flattened to rows; also written as kernels.csv."""
    path = os.path.join(results, "kernels.json")
    if not os.path.exists(path):
        return []
    with open(path) as f:
        runs = json.load(f).get("benchmarks", [])
    # With --benchmark_repetitions the aggregates are there: keep the medians
    # (this machine is shared and noisy), named like single runs.
    if any(b.get("aggregate_name") == "median" for b in runs):
        runs = [dict(b, name=b["name"].removesuffix("_median")) for b in runs if b.get("aggregate_name") == "median"]
    rows = []
    for b in runs:
        if b.get("error_occurred"):
            continue
        rows.append({"name": b["name"], "bytes_per_second": b.get("bytes_per_second", 0),
                     "items_per_second": b.get("items_per_second", 0), "kernel_GBps": b.get("kernel_GBps", "")})
    rows.sort(key=lambda r: r["name"])  # random interleaving shuffles the order of runs
    with open(os.path.join(results, "kernels.csv"), "w", newline="") as f:
        wr = csv.DictWriter(f, fieldnames=["name", "bytes_per_second", "items_per_second", "kernel_GBps"])
        wr.writeheader()
        wr.writerows(rows)
    return rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--results", required=True)
    ap.add_argument("--report", required=True)
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    rd = read(os.path.join(a.results, "rd.csv"))
    speed = read(os.path.join(a.results, "speed.csv"))
    memory = read(os.path.join(a.results, "memory.csv"))
    kernels = read_kernels(a.results)
    rel = os.path.relpath(a.results, os.path.dirname(os.path.abspath(a.report)))
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    seqs = sorted({r["sequence"] for r in rd})
    out = []
    w = out.append
    w("# Benchmarks\n")
    w(f"Produced by `scripts/bench{' --quick' if a.quick else ''}` at commit `{commit or 'unknown'}` on "
      f"{datetime.date.today().isoformat()}, on: {machine()}. This machine is shared and noisy: compare the figures "
      "of one run with each other; timings are medians of the repeats.\n")

    # Targets of the codec part 2 issue.
    w("## mcw against per-frame Draco (the codec targets)\n")
    w("Total bpvf (whole file) of mcw's default settings at the KG target, beside per-frame Draco at the same KG: "
      "measured here through libdraco at speed 0 (the `draco_encoder -cl 10` setting), interpolated between its "
      "quantization steps, and the issue's reference figure. Target: at least 3x smaller at KG 0.5, 2x at KG 0.1.\n")
    w("Sequences without a reference figure are judged against Draco measured here.\n")
    w("| sequence | KG % | mcw bpvf | Draco bpvf (here) | Draco bpvf (reference) | ratio (here) | ratio (reference) | target met |")
    w("|---|---|---|---|---|---|---|---|")
    for s in seqs:
        mcw_rows = [r for r in rd if r["sequence"] == s and r["coder"] == "mcw-default"]
        draco_rows = [r for r in rd if r["sequence"] == s and curve_of(r) == "draco-speed0"]
        for kg, need in ((0.5, 3.0), (0.1, 2.0)):
            m = [float(r["bpvf"]) for r in mcw_rows if r["setting"] == f"kg{kg:g}"]
            mb = m[0] if m else None
            d = interpolate(draco_rows, kg)
            ref = DRACO_REFERENCE.get(s)
            refv = None if ref is None else (ref[1] if kg == 0.5 else ref[0])
            ratio = None if (mb is None or refv is None) else refv / mb
            here = None if (mb is None or d is None) else d / mb
            judged = ratio if ratio is not None else here
            ok = "" if judged is None else ("yes" if judged >= need else "no")
            times = lambda v: "n/a" if v is None else f"{v:.2f}x"
            w(f"| {s} | {kg} | {fmt(mb, 3)} | {fmt(d)} | {fmt(refv)} | {times(here)} | {times(ratio)} | {ok} |")
    w("")

    # Rate-distortion per sequence.
    w("## Rate-distortion\n")
    w("bpvf (total) at KG 0.1 % and 0.5 % for every curve (log-log interpolation between measured points; "
      "`n/a` where the curve does not reach that KG). mcw curves: `default` (spatial prediction, compensation auto, "
      "(4,2), GOF 64), `paper` (the paper's scheme: `--predictor none --compensation on`), `lifting-20` (lifting (2,0)), `gof8`, "
      "`gof16`, `gof64-nocomp`. Baselines: Draco per frame at speeds 0/5/10 (8-14 bit positions), meshoptimizer's "
      "vertex codec per frame and on frame-to-frame deltas (10-16 bit, + zstd -19), PCA (Alexa-Mueller, k components, "
      "12 bit, + zstd). Every baseline's error is measured on its own decoded output.\n")
    for s in seqs:
        rows = [r for r in rd if r["sequence"] == s]
        by = defaultdict(list)
        for r in rows:
            by[curve_of(r)].append(r)
        w(f"### {s}\n")
        w("| curve | bpvf at KG 0.1 | bpvf at KG 0.5 | points |")
        w("|---|---|---|---|")
        for c in sorted(by, key=lambda c: (not c.startswith("mcw"), c)):
            pts = " ".join(f"({float(r['bpvf']):.2f}, {float(r['kg']):.3f})" for r in sorted(by[c], key=lambda r: float(r["bpvf"])))
            w(f"| {c} | {fmt(interpolate(by[c], 0.1))} | {fmt(interpolate(by[c], 0.5))} | {pts} |")
        w("")
        for geometry in (False, True):
            png = plot(a.results, s, rows, geometry)
            if png:
                w(f"![{s} {'geometry' if geometry else 'total'}]({rel}/{png})\n")

    # Speed.
    if speed:
        w("## Speed\n")
        w(f"mcw at `--kg 0.5`, default settings, from and to memory (disks do not count), median of the repeats, on "
          f"`{os.path.basename(speed[0]['sequence'])}`. Targets: encode at least 10 M and decode at least 25 M "
          "vertex-frames/s with 2 threads; 2 threads at least 1.6x faster than 1. Peak RSS: of the process during "
          "the encode or decode, the whole input sequence (and the decoded frames) held in memory included.\n")
        w("| backend | threads | encode M vertex-frames/s | decode M vertex-frames/s | encode MB/s | decode MB/s | bpvf "
          "| encode peak RSS MiB | decode peak RSS MiB |")
        w("|---|---|---|---|---|---|---|---|---|")
        for r in speed:
            w(f"| {r['backend']} | {r['threads']} | {float(r['encode_mvfps']):.2f} | {float(r['decode_mvfps']):.2f} | "
              f"{float(r['encode_mbps']):.1f} | {float(r['decode_mbps']):.1f} | {float(r['bpvf']):.3f} | "
              f"{r.get('encode_peak_rss_mib', '')} | {r.get('decode_peak_rss_mib', '')} |")
        seq = os.path.basename(speed[0]["sequence"]).rsplit(".", 1)[0]
        base = [r for r in rd if r["sequence"] == seq and not r["coder"].startswith("mcw")]
        if base:
            vf = None
            for r in rd:
                if r["sequence"] == seq and r["coder"] == "mcw-default":
                    vf = 8 * float(r["bytes"]) / float(r["bpvf"])
                    break
            if vf:
                w("\nBaselines on the same sequence (one thread, one run; vertex-frames/s; peak RSS of the process "
                  "for the row, the input and all decoded frames in memory included, PCA's with its SVD):\n")
                w("| coder | setting | encode M vertex-frames/s | decode M vertex-frames/s | bpvf | KG % | peak RSS MiB |")
                w("|---|---|---|---|---|---|---|")
                for r in base:
                    e, d = float(r["encode_s"]), float(r["decode_s"])
                    w(f"| {r['coder']} | {r['setting']} | {vf / e / 1e6 if e > 0 else 0:.2f} | "
                      f"{vf / d / 1e6 if d > 0 else 0:.2f} | {float(r['bpvf']):.2f} | {float(r['kg']):.3f} | "
                      f"{r.get('peak_rss_mib') or ''} |")
        w("")
    if memory:
        w("## Memory\n")
        w("Peak RSS of one encode (default settings) of the sequence played forward and back to k times its length. "
          "Target: within 20% from 1x to 8x.\n")
        w("| length | frames | peak RSS MiB | bytes out |")
        w("|---|---|---|---|")
        for r in memory:
            w(f"| {r['length_x']}x | {r['frames']} | {float(r['peak_rss_mib']):.1f} | {r['bytes']} |")
        base = float(memory[0]["peak_rss_mib"])
        w(f"\nGrowth from 1x to {memory[-1]['length_x']}x: {100 * (float(memory[-1]['peak_rss_mib']) / base - 1):+.1f} %.\n")
    if kernels:
        w("## Kernels\n")
        w("Google Benchmark of each kernel per backend on a GOF-sized buffer (64 frames x 10000 vertices, int32 xyz, "
          "in a 64-byte aligned buffer as the codec allocates it), median of 5 runs in random order; `lift` is one "
          "forward lifting level over the whole GOF. `padded`: frames `kernels::FramePitch` apart, on cache lines, "
          "as the codec's GOF buffers hold them; `packed`: frames back to back, so that with `vertices:10001` they "
          "sit at every alignment (the codec's layout before padding; with 10000, 12 V is a multiple of 64 and both "
          "are the same). "
          "OpenCL (PoCL on this CPU): the whole call (host buffers wrapped, kernel run, results mapped back) and, in "
          "parentheses, the kernel alone from profiling events. Targets: Highway lifting at least 50% of memcpy and "
          "4x scalar; OpenCL within 3x of Highway.\n")
        w("| benchmark | GB/s | M items/s |")
        w("|---|---|---|")
        for r in kernels:
            name = r.get("name", "")
            if not name:
                continue
            gbs = float(r["bytes_per_second"]) / 1e9 if r.get("bytes_per_second") else 0
            items = float(r["items_per_second"]) / 1e6 if r.get("items_per_second") else 0
            extra = f" ({float(r['kernel_GBps']):.1f})" if r.get("kernel_GBps") else ""
            label = (name.replace("backend(0=scalar,1=highway,2=opencl):0", "scalar")
                     .replace("backend(0=scalar,1=highway,2=opencl):1", "highway")
                     .replace("backend(0=scalar,1=highway,2=opencl):2", "opencl")
                     .replace("scheme(0=2.0,1=2.2,2=4.2):0", "(2,0)").replace("scheme(0=2.0,1=2.2,2=4.2):1", "(2,2)")
                     .replace("scheme(0=2.0,1=2.2,2=4.2):2", "(4,2)").replace("/real_time", "")
                     .replace("frames(0=packed,1=padded):0", "packed").replace("frames(0=packed,1=padded):1", "padded"))
            head, _, arg = label.rpartition("/")
            if arg in ("0", "1", "2"):  # the other kernels take the backend as their only argument
                label = f"{head}/{['scalar', 'highway', 'opencl'][int(arg)]}"
            w(f"| {label} | {gbs:.2f}{extra} | {items:.1f} |")
        w("")
    sweep = os.path.join(a.results, "paper_sweep.md")
    if os.path.exists(sweep):
        w("## Geometry compensation on and off\n")
        w("Total bpvf at KG 0.5 and 0.1 with compensation forced off and on (`bench/paper_sweep.sh`), for the "
          "paper's coefficient coder (`--predictor none`) and mcw's spatial predictor, lifting (2,0) and (4,2), "
          "GOF 8, 16 and 64. `on/off` below 1: compensation saves bits.\n")
        with open(sweep) as f:
            w(f.read())
    with open(a.report, "w") as f:
        f.write("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
