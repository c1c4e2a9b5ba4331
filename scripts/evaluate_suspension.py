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
Last, healthy runs with --mismatch 10 on rails without the short waves the
generators draw by default (min_wavelength 0.1, 0.2, 0.3 m instead of
0.05 m): the bank's damper-1 evidence leans on the rail's waves shorter
than about 0.3 m, whose level no track standard gives.
Each part also reports the spectral comparison that runs beside the bank
(core `spectral`, summary.json `spectral`; not yet in the monitor's
decisions): for the faulted runs, which hypothesis leads after 500 m and by
how much over healthy and over the best other element, at 20, 40, 70 km/h;
for healthy runs, each hypothesis's largest margin over healthy.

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


def run(track, speed, seed, mismatch, length, fault=None, min_wavelength=None):
    spec = f"{track},track_length={length},seed={seed}"
    if min_wavelength is not None:
        spec += f",min_wavelength={min_wavelength}"
    cmd = [binary(), "monitor", "--synthetic", spec,
           "--speed", str(speed), "--seed", str(seed), "--mismatch", str(mismatch),
           "--range", "4", "--json"]
    if fault:
        cmd += ["--fault", fault]
    return json.loads(subprocess.run(cmd, capture_output=True, text=True, check=True).stdout)


def finding(r):
    """The spectral comparison's first finding, as text."""
    f = r["spectral"]["first_finding"]
    return f"{f['element']} at {f['fraction']:.2f}, {f['distance_m']:.0f} m" if f else "none"


def note_spectral_peaks(peaks, r, where):
    """Keeps each hypothesis's largest spectral margin over healthy."""
    for h in r["spectral"]["hypotheses"]:
        name = f'{h["element"]}@{h["fraction"]:.2f}'
        if h["peak"] is not None and h["peak"] > peaks.get(name, (-1e9,))[0]:
            peaks[name] = (h["peak"], where)


def main():
    cases = [None] + [f"{e}=0" for e in ELEMENTS] + [f"{e}=0.5" for e in DAMPERS]
    header = None
    for c in cases:
        r = run("fra:5", 40, 5, 0, 6000, c)
        mg = r["suspension_margins"]
        if header is None:
            names = [f'{m["element"]}@{m["fraction"]:.2f}' for m in mg]
            print("| plant | first event | spectral: first finding | " + " | ".join(names) + " |")
            print("|---|---|---|" + "---|" * len(names))
            header = True
        f = r["suspension_fault"]
        first = f"{f['element']} at {f['fraction']:.2f}, {f['distance_m']:.0f} m" if f else "none"
        print(f"| {c or 'healthy'} | {first} | {finding(r)} | "
              + " | ".join(f"{m['rate_per_m']:.2f}" for m in mg) + " |")
        sys.stdout.flush()
    print("\n| plant (FRA 5, 1.5 km) | spectral leader after 500 m at 20 / 40 / 70 km/h: margin over healthy, over the best other element | first finding at 20 / 40 / 70 km/h |")
    print("|---|---|---|")
    for c in cases[1:]:
        cells, findings = [], []
        for speed in [20, 40, 70]:
            r = run("fra:5", speed, 5, 0, 1500, c)
            findings.append(finding(r))
            h = r["spectral"]["hypotheses"]
            best = max(h, key=lambda m: m["at_500_m"])
            other = max(m["at_500_m"] for m in h if m["element"] != best["element"])
            cells.append(f"{best['element']}@{best['fraction']:.2f} {best['at_500_m']:.0f}, "
                         f"{best['at_500_m'] - other:.0f}")
        print(f"| {c} | " + " / ".join(cells) + " | " + " / ".join(findings) + " |")
        sys.stdout.flush()
    print()
    false, spectral_false, km = [], [], 0.0
    peaks, spectral_peaks = {}, {}
    for track in ["fra:4", "fra:5", "fra:6", "german:low", "german:high"]:
        for speed in [20, 40, 70]:
            for seed, length in [(7, 10000), (1, 2000), (2, 2000)]:
                r = run(track, speed, seed, 10, length)
                km += length / 1000
                for p in r["suspension_peaks"]:
                    name = f'{p["element"]}@{p["fraction"]:.2f}'
                    if p["peak_margin"] is not None and p["peak_margin"] > peaks.get(name, (-1e9,))[0]:
                        peaks[name] = (p["peak_margin"], f"{track} {speed} km/h seed {seed}")
                note_spectral_peaks(spectral_peaks, r, f"{track} {speed} km/h seed {seed}")
                if r["spectral"]["first_finding"]:
                    spectral_false.append(f"{track} {speed} km/h seed {seed}: {finding(r)}")
                if r["suspension_fault"]:
                    f = r["suspension_fault"]
                    false.append(f"{track} {speed} km/h seed {seed}: {f['element']} at {f['distance_m']:.0f} m")
    print(f"healthy, --mismatch 10: {len(false)} runs with a suspension event in {km:.0f} km")
    for f in false:
        print(f"- {f}")
    print(f"spectral comparison: {len(spectral_false)} runs with a finding")
    for f in spectral_false:
        print(f"- {f}")
    # What a threshold has to clear: each hypothesis's largest margin over
    # the healthy model on these healthy runs (summary.json suspension_peaks).
    print("\n| hypothesis | largest margin on a healthy run, nats | run | spectral: largest margin | run |")
    print("|---|---|---|---|---|")
    for name, (m, where) in peaks.items():
        spectral, spectral_where = spectral_peaks.get(name, (float("nan"), "-"))
        print(f"| {name} | {m:.0f} | {where} | {spectral:.0f} | {spectral_where} |")
    print("\n| shortest rail wave | healthy runs (--mismatch 10, 3 km) with a suspension event | events | spectral: runs with a finding | spectral: largest margin |")
    print("|---|---|---|---|---|")
    for min_wavelength in [0.1, 0.2, 0.3]:
        hits, n, short, spectral_hits = [], 0, {}, 0
        for track in ["fra:4", "fra:5", "fra:6", "german:low", "german:high"]:
            for speed in [20, 40, 70]:
                r = run(track, speed, 3, 10, 3000, min_wavelength=min_wavelength)
                note_spectral_peaks(short, r, f"{track} {speed} km/h")
                spectral_hits += r["spectral"]["first_finding"] is not None
                n += 1
                f = r["suspension_fault"]
                if f:
                    hits.append(f"{track} {speed} km/h: {f['element']} at {f['distance_m']:.0f} m")
        name, (m, where) = max(short.items(), key=lambda kv: kv[1][0])
        print(f"| {min_wavelength} m | {len(hits)} of {n} | {'; '.join(hits) or '-'} "
              f"| {spectral_hits} of {n} | {m:.0f} ({name}, {where}) |")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
