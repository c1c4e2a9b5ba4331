#!/usr/bin/env python3
"""Suspension-health figures of issue 5 (work in progress): each broken
element of bogie 1, and 50 % dampers, on FRA 5 at 40 km/h (6 km, seed 5,
ADXL355 at +-4 g): the first `suspension_fault` event, and the bank's
steady-state evidence rate per hypothesis (`suspension_margins` of
summary.json: mean margin over healthy after three forgetting windows,
divided by the window: nats per metre; the margin grows to about rate x
1000 m, the window).
Then healthy runs with --mismatch 10 (false alarms), and each hypothesis's
largest margin over the healthy model on them (what a threshold must clear).

Usage: python3 scripts/evaluate_suspension.py   (needs a release build;
binary: $RAILMON, else $CARGO_TARGET_DIR/release/railmon, else target/release/railmon)."""
import json, os, subprocess, sys

ELEMENTS = ["primary.spring.1", "primary.damper.1", "primary.spring.2", "primary.damper.2",
            "secondary.spring.1", "secondary.damper.1"]
DAMPERS = ["primary.damper.1", "primary.damper.2", "secondary.damper.1"]


def binary():
    if os.environ.get("RAILMON"):
        return os.environ["RAILMON"]
    return os.path.join(os.environ.get("CARGO_TARGET_DIR", "target"), "release", "railmon")


def run(track, speed, seed, mismatch, length, fault=None):
    cmd = [binary(), "monitor", "--synthetic", f"{track},track_length={length},seed={seed}",
           "--speed", str(speed), "--seed", str(seed), "--mismatch", str(mismatch),
           "--range", "4", "--json"]
    if fault:
        cmd += ["--fault", fault]
    return json.loads(subprocess.run(cmd, capture_output=True, text=True, check=True).stdout)


def main():
    cases = [None] + [f"{e}=0" for e in ELEMENTS] + [f"{e}=0.5" for e in DAMPERS]
    header = None
    for c in cases:
        r = run("fra:5", 40, 5, 0, 6000, c)
        mg = r["suspension_margins"]
        if header is None:
            names = [f'{m["element"]}@{m["fraction"]:.2f}' for m in mg]
            print("| plant | first event | " + " | ".join(names) + " |")
            print("|---|---|" + "---|" * len(names))
            header = True
        f = r["suspension_fault"]
        first = f"{f['element']} at {f['fraction']:.2f}, {f['distance_m']:.0f} m" if f else "none"
        print(f"| {c or 'healthy'} | {first} | " + " | ".join(f"{m['rate_per_m']:.2f}" for m in mg) + " |")
        sys.stdout.flush()
    print()
    false, km = [], 0.0
    peaks = {}
    for track in ["fra:4", "fra:5", "fra:6", "german:low", "german:high"]:
        for speed in [20, 40, 70]:
            for seed, length in [(7, 10000), (1, 2000), (2, 2000)]:
                r = run(track, speed, seed, 10, length)
                km += length / 1000
                for p in r["suspension_peaks"]:
                    name = f'{p["element"]}@{p["fraction"]:.2f}'
                    if p["peak_margin"] is not None and p["peak_margin"] > peaks.get(name, (-1e9,))[0]:
                        peaks[name] = (p["peak_margin"], f"{track} {speed} km/h seed {seed}")
                if r["suspension_fault"]:
                    f = r["suspension_fault"]
                    false.append(f"{track} {speed} km/h seed {seed}: {f['element']} at {f['distance_m']:.0f} m")
    print(f"healthy, --mismatch 10: {len(false)} runs with a suspension event in {km:.0f} km")
    for f in false:
        print(f"- {f}")
    # What a threshold has to clear: each hypothesis's largest margin over
    # the healthy model on these healthy runs (summary.json suspension_peaks).
    print("\n| hypothesis | largest margin on a healthy run, nats | run |")
    print("|---|---|---|")
    for name, (m, where) in peaks.items():
        print(f"| {name} | {m:.0f} | {where} |")


if __name__ == "__main__":
    main()
