#!/usr/bin/env python3
"""An independent yardstick for railmon's track quality (issue 19, item 5):
the onboard monitor's D1 output scored against EN 13848's D1 of the TRUE
profile, computed here with numpy and nothing of railmon's code.

What is independent of railmon
------------------------------
* The tracks. Random vertical profiles generated here (not with `railmon
  track generate`) from the published one-sided track spectra, in the
  convention railmon also uses (host-sim/src/track/spectra.rs, read only to
  check the convention): S(Omega) one-sided in m^2/(rad/m) over Omega = 2 pi /
  lambda in rad/m, sigma^2 = integral_0^inf S dOmega.
  - FRA classes 4, 5, 6: S = k A_v Omega_c^2 / (Omega^2 (Omega^2 + Omega_c^2)),
    k = 0.25, Omega_c = 0.8245 rad/m, A_v = 0.5376, 0.2095, 0.0339 cm^2 rad/m
    (classes 4, 5, 6). Source: Hamid, A. & Yang, T.-L. (1981), "Analytical
    descriptions of track geometry variations", and Garg, V. K. & Dukkipati,
    R. V. (1984), "Dynamics of Railway Vehicle Systems" (the FRA table; k is
    their 0.25-1.0 factor, 0.25 the usual choice), in the metric form
    tabulated in Zhai, W. (2020), "Vehicle-Track Coupled Dynamics".
  - German low / high interference (ORE B176, as used in the Chinese
    literature, e.g. Zhai 2020 and Lei Xiaoyan's papers):
    S = A_v Omega_c^2 / ((Omega^2 + Omega_r^2)(Omega^2 + Omega_c^2)),
    Omega_c = 0.8246 rad/m, Omega_r = 0.0206 rad/m, A_v = 4.032e-7 m rad
    (low) and 1.080e-6 m rad (high).
  A profile is a sum of cosines with seeded uniform random phases,
  z(x) = sum_i sqrt(2 S(Omega_i) dOmega) cos(Omega_i x + phi_i), at
  Omega_i = 2 pi i / L (dOmega = 2 pi / L, L the track's length) for every
  wavelength from 1 m to 120 m: the content is limited to that band, and
  the profile is periodic over L, so the FFT band-pass of the truth below
  is exact. Spacing 0.25 m, 3 km by default, written as a railmon track
  CSV (`#` metadata lines, header `distance_m,vertical_m`, metres,
  |value| < 0.1 m; host-sim/src/track/file.rs).
* The yardstick. D1 (EN 13848-1/-5 longitudinal level, 3-25 m) of the true
  profile: a zero-phase band-pass by FFT of the whole profile (mean
  removed; the bins outside 1/25 <= 1/lambda <= 1/3 cycles/m zeroed;
  inverse FFT). Section statistics as EN 13848-5 uses them: peak |D1| per
  25 m and per 100 m section, standard deviation per 200 m section.

What is compared with it, on the same sections
----------------------------------------------
(a) the estimator: DIR/estimated_profile.csv (the monitor's unfiltered rail
    estimate under wheelset 1, every observer step, settled or not,
    interpolated onto the track file's axis; host-sim/src/evaluation/
    ride_files.rs) band-passed the same way by FFT: what the best off-line
    filtering of the board's estimate gives. The estimate's level is not
    observable (it wanders by tens of centimetres over kilometres) and
    restarts at every observer reset (each stop): the file then bridges the
    gap with a straight line and the level jumps. So the estimate is split
    into stretches at each non-start-up `filter_reset` event's track
    position, the straight bridge at a stretch's start is dropped (points
    whose second difference is zero to rounding), and in each stretch
    D1(estimate) = D1(truth) + D1(estimate - truth): the yardstick plus the
    FFT band-pass of the estimation error alone, made periodic by the line
    through its end points taken off and a point reflection at each end (no
    step, no kink: the error is mostly a smooth drift). Linear, so it is the
    band-passed estimate, but the ringing of a brick-wall filter at a finite
    record's ends acts on the smooth error instead of on the whole profile,
    whose 25-120 m waves ring by 10 % of D1 200 m into a record. The
    estimate band-passed directly (least-squares line off, mirrored) is
    reported beside it for reference. Correlation and r.m.s. error ratio
    are over the covered length EXCLUDING ITS FIRST 200 m AND ITS LAST
    100 m (and the bridges). Its sections are the monitor's own (below),
    over the estimate's samples in them (none in a bridge).
(b) the monitor's own section statistics, the `kind == "section"` lines of
    DIR/events.jsonl. `start_m` is on the monitor's distance axis (its
    track-quality origin plus k L, D1 positions already shifted by the
    causal band-pass's group delay: core/src/track/mod.rs and
    core/src/monitor/mod.rs); the track file's axis is that plus the run's
    start, `track_position_m - distance_m` of any event. Unknown fields are
    ignored; a section with `"settling": true` is left out and counted;
    `"zero_phase": true` is counted. The monitor reports 25 m and 100 m
    sections; the 200 m standard deviation of (b) is a 200 m section's if it
    reports them, else two consecutive 100 m sections' pooled,
    sqrt((s1^2 + s2^2) / 2) (their means, about 0 for D1, are not
    reported).
(b)'s filter alone, a diagnostic and not a yardstick: the true profile
    through the causal band-pass core/src/track/mod.rs documents (two 2nd-
    order Butterworth sections, attributed back by the band-centre group
    delay), re-implemented here from that description, on (b)'s sections:
    the part of (b)'s error that is its filter's (the brick-wall D1 and a
    2nd-order Butterworth D1 differ by millimetres on these spectra, whose
    power grows as 1/Omega^4 above 25 m), not its estimate's.
Peak errors are |peak_est - peak_true| per section, the 200 m figure is
|std_est / std_true - 1|; each is the largest over the run's sections.

Usage
-----
  python3 scripts/evaluate_track_quality.py [--self-test] [--quick]
      [--seeds N] [--length M] [--jobs N] [--keep DIR]
(--keep DIR copies the tracks and every run's output directory there.)
The binary is $RAILMON, else $CARGO_TARGET_DIR/release/railmon, else
target/release/railmon (cargo build --release -p railmon-sim). The grid:
tracks FRA 4/5/6, German low/high; 20, 40, 70 km/h; --mismatch 0 and 10;
seeds 1..N (the seed of both the track and the run); stops none, 300:10,
200:20 (a combination railmon refuses, stops closer than twice the
braking distance, e.g. 70 km/h every 300 m, is listed as not run).
What it prints also goes to docs/validation/track-quality-table.md
(scripts/validation_table.py). Needs numpy.
"""
import argparse
import concurrent.futures
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

import validation_table

DX = 0.25                      # track spacing, m
BAND_M = (3.0, 25.0)           # D1 wavelengths, m
WAVES_M = (1.0, 120.0)         # generated wavelengths, m
SKIP_START_M, SKIP_END_M = 200.0, 100.0
LIMIT_M = 0.1                  # railmon's MAX_IRREGULARITY_M

FRA_AV_CM2 = {4: 0.5376, 5: 0.2095, 6: 0.0339}
FRA_OMEGA_C, FRA_K = 0.8245, 0.25
GERMAN_OMEGA_C, GERMAN_OMEGA_R = 0.8246, 0.0206
GERMAN_AV = {"low": 4.032e-7, "high": 1.080e-6}

TRACKS = ["fra:4", "fra:5", "fra:6", "german:low", "german:high"]
SPEEDS = [20, 40, 70]
MISMATCHES = [0, 10]
STOPS = [None, "300:10", "200:20"]

TARGETS = {"corr": 0.97, "rms": 0.10, "peak100_mm": 1.0, "std200": 0.05}


# ---------------------------------------------------------------- spectra
def psd(track, omega):
    """One-sided S(Omega), m^2/(rad/m), Omega in rad/m."""
    o2 = np.asarray(omega, float) ** 2
    family, level = track.split(":")
    if family == "fra":
        c2 = FRA_OMEGA_C ** 2
        return FRA_K * FRA_AV_CM2[int(level)] * 1e-4 * c2 / (o2 * (o2 + c2))
    if family == "german":
        c2, r2 = GERMAN_OMEGA_C ** 2, GERMAN_OMEGA_R ** 2
        return GERMAN_AV[level] * c2 / ((o2 + r2) * (o2 + c2))
    raise ValueError(track)


def generate(track, seed, length_m=3000.0, dx=DX):
    """(x, z): a sum of cosines at Omega_i = 2 pi i / L for wavelengths
    1-120 m, amplitudes sqrt(2 S dOmega), seeded random phases."""
    n = int(round(length_m / dx))
    x = np.arange(n + 1) * dx
    length_m = n * dx
    i = np.arange(int(math.ceil(length_m / WAVES_M[1])), int(length_m / WAVES_M[0]) + 1)
    omega = 2 * np.pi * i / length_m
    amp = np.sqrt(2 * psd(track, omega) * 2 * np.pi / length_m)
    rng = np.random.default_rng([seed, TRACKS.index(track) if track in TRACKS else 99])
    phase = rng.uniform(0, 2 * np.pi, len(i))
    z = np.zeros_like(x)
    for k in range(0, len(i), 200):
        s = slice(k, k + 200)
        z += (amp[s, None] * np.cos(omega[s, None] * x[None, :] + phase[s, None])).sum(0)
    return x, z


def write_track(path, track, seed, x, z):
    if not np.all(np.abs(z) < LIMIT_M):
        raise ValueError(f"{track} seed {seed}: |z| reaches {np.abs(z).max():.3f} m")
    with open(path, "w") as f:
        f.write(f"# source: scripts/evaluate_track_quality.py, {track} one-sided spectrum, "
                f"sum of cosines with random phases, wavelengths {WAVES_M[0]:g}-{WAVES_M[1]:g} m\n")
        f.write(f"# seed: {seed}\n")
        f.write("# units: metres (distance_m along the track, vertical_m positive up)\n")
        f.write(f"# spacing: {DX} m\n")
        f.write("distance_m,vertical_m\n")
        for xi, zi in zip(x, z):
            f.write(f"{xi:.2f},{zi:.9e}\n")


# ---------------------------------------------------------------- D1 by FFT
def d1_fft(y, dx=DX, ext="even"):
    """Zero-phase D1 band-pass by FFT: the bins outside 1/25..1/3 cycles/m
    zeroed. ext says how the record is made periodic: "periodic" (it is one
    period: mean removed only); "even" (least-squares line removed, then
    mirrored: no step at the ends, a kink); "odd" (the line through its end
    points removed, then point-reflected at each end: no step nor kink, for
    a smooth signal such as an estimation error that drifts)."""
    y = np.asarray(y, float)
    n = len(y)
    t = np.arange(n)
    if ext == "periodic":
        w = y - y.mean()
    elif ext == "even":
        w = y - np.polyval(np.polyfit(t, y, 1), t) if n > 2 else y - y.mean()
        w = np.concatenate([w, w[::-1]])
    elif ext == "odd":
        w = y - (y[0] + (y[-1] - y[0]) * t / max(1, n - 1))
        w = np.concatenate([w, -w[-2:0:-1]])
    else:
        raise ValueError(ext)
    spec = np.fft.rfft(w)
    f = np.fft.rfftfreq(len(w), dx)
    spec[(f < 1 / BAND_M[1]) | (f > 1 / BAND_M[0])] = 0
    return np.fft.irfft(spec, len(w))[:n]


def truth_d1(z):
    """The true profile's D1: the file holds one period plus its first point again."""
    d = d1_fft(z[:-1], ext="periodic")
    return np.append(d, d[0])


def section_stats(x, d, start, length):
    """(peak |d|, population std, samples) over x in [start, start+length)."""
    m = (x >= start) & (x < start + length)
    if not m.any():
        return None
    v = d[m]
    return float(np.abs(v).max()), float(v.std()), int(m.sum())


# ---------------------------------------------------------------- one run
def binary():
    if os.environ.get("RAILMON"):
        return os.environ["RAILMON"]
    return os.path.join(os.environ.get("CARGO_TARGET_DIR", "target"), "release", "railmon")


def read_csv(path):
    """(distance_m, vertical_m) of a railmon profile CSV: `#` lines anywhere, a header naming the columns."""
    rows, cols = [], None
    with open(path) as f:
        for line in f:
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            if cols is None:
                cols = [c.strip() for c in line.split(",")]
                continue
            rows.append([float(v) for v in line.split(",")])
    a = np.array(rows, float).reshape(-1, len(cols))
    return a[:, cols.index("distance_m")], a[:, cols.index("vertical_m")]


def read_events(path):
    ev = []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if line:
                ev.append(json.loads(line))
    return ev


def stretches(xe, ye, resets):
    """Index ranges of the estimate between restarts, the straight bridge at
    each stretch's start (and any to its end) left out."""
    cuts = [0] + [int(np.searchsorted(xe, r)) for r in sorted(resets)] + [len(xe)]
    out = []
    for a, b in zip(cuts[:-1], cuts[1:]):
        if b - a < 3:
            continue
        y = ye[a:b]
        flat = np.abs(np.diff(y, 2)) <= 1e-12 * max(1e-3, float(np.abs(y).max()))
        s = 0
        while s < len(flat) and flat[s]:
            s += 1
        e = len(flat)
        while e > s and flat[e - 1]:
            e -= 1
        # (flat[j] is about points j..j+2: points 0..s+1 lie on the bridge, and
        # the first estimate after it is between points s+1 and s+2.)
        a2 = a + s + 2 if s else a
        b2 = a + e + 1 if e < len(flat) else b
        if b2 - a2 >= 16:
            out.append((a2, b2))
    return out


def braking_m(kmh, accel=1.0, jerk=1.0):
    v = kmh / 3.6
    return v * v / (2 * accel) + v * accel / (2 * jerk)


def feasible(kmh, stops):
    if stops is None:
        return True
    parts = stops.split(":")
    accel = float(parts[2]) if len(parts) > 2 else 1.0
    return float(parts[0]) >= 2 * braking_m(kmh, accel)


def causal_d1_reference(z, dx=DX):
    """Diagnostic only, not the yardstick: D1 through the causal filter railmon
    documents for its onboard analysis (core/src/track/mod.rs's module docs: a
    2nd-order Butterworth high-pass at 1/25 m^-1 then a 2nd-order Butterworth
    low-pass at 1/3 m^-1, bilinear, pre-warped; values attributed to their
    position minus the group delay at sqrt(3 * 25) m), re-implemented here
    from that description. Returns (d1, delay_m): what (b) would give with a
    perfect estimate and no restarts, so (b)'s error splits into the
    filter's and the estimator's."""
    def design(kc, hp):
        k = math.tan(math.pi * kc * dx)
        n = 1 / (1 + math.sqrt(2) * k + k * k)
        b = [n, -2 * n, n] if hp else [k * k * n, 2 * k * k * n, k * k * n]
        return b, [2 * (k * k - 1) * n, (1 - math.sqrt(2) * k + k * k) * n]

    def run(b, a, x, prime):
        g = sum(b) / (1 + a[0] + a[1])
        y0 = g * prime
        z2 = b[2] * prime - a[1] * y0
        z1 = y0 - b[0] * prime
        out = np.empty_like(x)
        for i, v in enumerate(x.tolist()):
            o = b[0] * v + z1
            z1 = b[1] * v - a[0] * o + z2
            z2 = b[2] * v - a[1] * o
            out[i] = o
        return out

    (bh, ah), (bl, al) = design(1 / BAND_M[1], True), design(1 / BAND_M[0], False)
    hp = run(bh, ah, np.asarray(z, float), z[0])
    d1 = run(bl, al, hp, hp[0])

    def phase(lam):
        w = np.exp(-1j * 2 * np.pi * dx / lam * np.arange(3))
        h = (np.dot(bh, w) / (1 + np.dot([0] + ah, w))) * (np.dot(bl, w) / (1 + np.dot([0] + al, w)))
        return np.angle(h)

    centre = math.sqrt(BAND_M[0] * BAND_M[1])
    th = 2 * np.pi * dx / centre
    eps = th * 1e-4
    lam = lambda t: 2 * np.pi * dx / t
    dphi = np.angle(np.exp(1j * (phase(lam(th + eps)) - phase(lam(th - eps)))))
    return d1, -dphi / (2 * eps) * dx


def analyse(track_x, track_z, truth, out_dir, summary, stops, length_m, reference):
    """The figures of one run (see the module docs)."""
    ev = read_events(os.path.join(out_dir, "events.jsonl"))
    xe, ye = read_csv(os.path.join(out_dir, "estimated_profile.csv"))
    offset = 0.0
    for e in ev:
        if "track_position_m" in e and "distance_m" in e:
            offset = e["track_position_m"] - e["distance_m"]
            break
    resets_at = [e["track_position_m"] for e in ev
                 if e.get("kind") == "filter_reset" and e.get("reason") != "startup"]
    idx = np.searchsorted(track_x, xe)
    if not np.allclose(track_x[np.clip(idx, 0, len(track_x) - 1)], xe, atol=1e-6):
        raise ValueError(f"{out_dir}: estimated_profile.csv is off the track's grid")
    zt, dt = track_z[idx], truth[idx]
    # (a): the truth's D1 plus the D1 of the estimation error, stretch by
    # stretch; and, for reference, the estimate itself band-passed by stretch.
    d1e = np.full(len(xe), np.nan)
    d1d = np.full(len(xe), np.nan)
    for a, b in stretches(xe, ye, resets_at):
        d1e[a:b] = dt[a:b] + d1_fft(ye[a:b] - zt[a:b], ext="odd")
        d1d[a:b] = d1_fft(ye[a:b])
    ok_e = ~np.isnan(d1e)
    covered = (xe[0], xe[-1])
    scored = (xe >= covered[0] + SKIP_START_M) & (xe <= covered[1] - SKIP_END_M) & ok_e
    r = {"a_len_m": float(scored.sum() * DX), "bridged_m": float((~ok_e).sum() * DX)}
    # "clean": also without 10 m before and 35 m after each restart (its
    # bridge and the estimator's resettling, about 20 m).
    near = np.zeros(len(xe), bool)
    for q in resets_at:
        near |= (xe >= q - 10.0) & (xe < q + 35.0)
    for key, d, mask in (("a", d1e, scored), ("direct", d1d, scored), ("a_clean", d1e, scored & ~near)):
        if mask.sum() > 10:
            r[f"{key}_corr"] = float(np.corrcoef(d[mask], dt[mask])[0, 1])
            r[f"{key}_rms"] = float(np.sqrt(np.mean((d[mask] - dt[mask]) ** 2))
                                    / np.sqrt(np.mean(dt[mask] ** 2)))
        else:
            r[f"{key}_corr"] = r[f"{key}_rms"] = float("nan")
    # The monitor's sections, on the track's axis.
    secs = {}
    r["settling"] = r["zero_phase"] = 0
    for e in ev:
        if e.get("kind") != "section":
            continue
        if e.get("settling") is True:
            r["settling"] += 1
            continue
        if e.get("zero_phase") is True:
            r["zero_phase"] += 1
        start = float(e["start_m"]) + offset
        length = float(e["length_m"])
        if start < track_x[0] - 1e-9 or start + length > track_x[-1] + 1e-9:
            continue
        secs.setdefault(round(length, 6), []).append((start, float(e["peak_m"]), float(e["std_m"])))
    origin = min((s[0] for v in secs.values() for s in v), default=covered[0])
    ref_d1, ref_delay = reference
    xr = track_x - ref_delay  # the reference's attributed positions

    def grid(length):
        g = secs.get(length)
        if g is None:  # no monitor sections of this length: a grid from the monitor's origin
            k0 = math.ceil((covered[0] - origin) / length - 1e-9)
            g = [(origin + k * length, None, None)
                 for k in range(k0, int((covered[1] - origin) // length))]
        return g

    late_m = covered[0] + SKIP_START_M  # "late": sections starting after the first 200 m

    def clean(start, length):
        """Late, and no restart in the section nor within 25 m of it."""
        return start >= late_m and not any(start - 25.0 <= q < start + length + 25.0 for q in resets_at)

    for length, key in ((100.0, "100"), (25.0, "25")):
        err = {"a": [], "direct": [], "b": [], "ref": [], "a_late": [], "b_late": [],
               "a_clean": [], "b_clean": []}
        for start, peak, _ in grid(length):
            t = section_stats(track_x, truth, start, length)
            if peak is not None:
                err["b"].append(abs(peak - t[0]))
                if start >= late_m:
                    err["b_late"].append(abs(peak - t[0]))
                if clean(start, length):
                    err["b_clean"].append(abs(peak - t[0]))
                err["ref"].append(abs(section_stats(xr, ref_d1, start, length)[0] - t[0]))
            a = section_stats(xe[ok_e], d1e[ok_e], start, length)
            if a is not None:
                err["a"].append(abs(a[0] - t[0]))
                if start >= late_m:
                    err["a_late"].append(abs(a[0] - t[0]))
                if clean(start, length):
                    err["a_clean"].append(abs(a[0] - t[0]))
                err["direct"].append(abs(section_stats(xe[ok_e], d1d[ok_e], start, length)[0] - t[0]))
        for k, v in err.items():
            base, _, tail = k.partition("_")
            r[f"{base}_peak{key}{'_' + tail if tail else ''}_mm"] = max(v) * 1e3 if v else float("nan")
        r[f"sections{key}"] = len(err["b"])
    # 200 m standard deviations: the monitor's 200 m sections, else 100 m pairs pooled.
    if 200.0 in secs:
        pairs = [(s, sd, None) for s, _, sd in secs[200.0]]
    else:
        hund = {round((s - origin) / 100.0): (s, sd) for s, _, sd in secs.get(100.0, [])}
        pairs = [(hund[k][0], math.sqrt(0.5 * (hund[k][1] ** 2 + hund[k + 1][1] ** 2)), k)
                 for k in sorted(hund) if k % 2 == 0 and k + 1 in hund]
    err = {"a": [], "direct": [], "b": [], "ref": [], "a_late": [], "b_late": [],
           "a_clean": [], "b_clean": []}
    for start, sd, k in pairs:
        t = section_stats(track_x, truth, start, 200.0)
        if t is None or t[1] <= 0:
            continue
        err["b"].append(abs(sd / t[1] - 1))
        if start >= late_m:
            err["b_late"].append(abs(sd / t[1] - 1))
        if clean(start, 200.0):
            err["b_clean"].append(abs(sd / t[1] - 1))
        if k is None:
            ref_sd = section_stats(xr, ref_d1, start, 200.0)[1]
        else:  # pooled the same way as (b)
            halves = [section_stats(xr, ref_d1, start + h, 100.0)[1] for h in (0.0, 100.0)]
            ref_sd = math.sqrt(0.5 * (halves[0] ** 2 + halves[1] ** 2))
        err["ref"].append(abs(ref_sd / t[1] - 1))
        a = section_stats(xe[ok_e], d1e[ok_e], start, 200.0)
        if a is not None and a[2] > 0.5 * t[2]:
            err["a"].append(abs(a[1] / t[1] - 1))
            if start >= late_m:
                err["a_late"].append(abs(a[1] / t[1] - 1))
            if clean(start, 200.0):
                err["a_clean"].append(abs(a[1] / t[1] - 1))
            err["direct"].append(abs(section_stats(xe[ok_e], d1d[ok_e], start, 200.0)[1] / t[1] - 1))
    for k, v in err.items():
        base, _, tail = k.partition("_")
        r[f"{base}_std200{'_' + tail if tail else ''}"] = max(v) if v else float("nan")
    r["sections200"] = len(err["b"])
    r["sensor_faults"] = sum(1 for e in ev if e.get("kind") == "sensor_fault")
    r["false_events"] = sorted(f"{e.get('kind')} {e.get('fault') or e.get('element') or ''} at "
                               f"{e.get('track_position_m', float('nan')):.1f} m, {e.get('time_s', float('nan')):.2f} s"
                               for e in ev if e.get("kind") in ("sensor_fault", "suspension_fault"))
    r["suspension_faults"] = sum(1 for e in ev if e.get("kind") == "suspension_fault")
    r["resets"] = int(summary.get("resets", 0))
    r["reset_reasons"] = sorted({e.get("reason", "?") for e in ev
                                 if e.get("kind") == "filter_reset" and e.get("reason") != "startup"})
    r["stops"] = (0 if stops is None else
                  int((length_m + 1e-9) // float(stops.split(":")[0])))
    r["t0_events"] = sorted({e.get("kind") for e in ev
                             if e.get("time_s", 1) == 0 and e.get("kind") != "filter_reset"})
    # What the estimate's level does: its largest departure from the truth,
    # and its largest jump over a restart's bridge, m.
    err_lv = ye - zt
    r["max_level_error_mm"] = float(np.abs(err_lv).max() * 1e3)
    jumps = []
    for a, b in zip(stretches(xe, ye, resets_at)[:-1], stretches(xe, ye, resets_at)[1:]):
        jumps.append(abs(err_lv[b[0]] - err_lv[a[1] - 1]))
    r["max_level_jump_mm"] = max(jumps) * 1e3 if jumps else 0.0
    return r


def one_run(job):
    track, speed, mismatch, seed, stops, track_file, length_m, keep = job
    x, z = read_csv(track_file)
    truth = truth_d1(z)
    reference = causal_d1_reference(z)
    out = tempfile.mkdtemp(prefix="railmon-tq-")
    try:
        cmd = [binary(), "monitor", "--sensors", "bogie", "--track", track_file, "--speed", str(speed),
               "--seed", str(seed), "--mismatch", str(mismatch), "--out", out, "--json"]
        if stops:
            cmd += ["--stops", stops]
        t0 = time.time()
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            return job, {"error": p.stderr.strip()[-400:]}
        summary = json.loads(p.stdout)
        r = analyse(x, z, truth, out, summary, stops, length_m, reference)
        r["railmon_d1_corr"] = summary["track_d1"]["correlation"]
        r["seed"] = seed
        r["wall_s"] = time.time() - t0
        if keep:
            dest = os.path.join(keep, f"{track.replace(':', '')}-{speed}-{mismatch}-{seed}-"
                                      f"{(stops or 'none').replace(':', '_')}")
            shutil.rmtree(dest, ignore_errors=True)
            shutil.copytree(out, dest)
        return job, r
    finally:
        shutil.rmtree(out, ignore_errors=True)


# ---------------------------------------------------------------- self-test
def welch(z, dx, nseg):
    """One-sided Welch PSD (Hann, 50 % overlap), m^2/(cycle/m)."""
    w = np.hanning(nseg)
    step = nseg // 2
    segs = [z[i:i + nseg] for i in range(0, len(z) - nseg + 1, step)]
    p = np.mean([np.abs(np.fft.rfft((s - s.mean()) * w)) ** 2 for s in segs], axis=0)
    p *= 2 * dx / (w ** 2).sum()
    return np.fft.rfftfreq(nseg, dx), p


def self_test():
    ok = True

    def check(cond, what):
        nonlocal ok
        print(f"{'ok  ' if cond else 'FAIL'} {what}")
        ok &= bool(cond)

    n = 12000
    x = np.arange(n) * DX  # 3000 m, integer periods of 2, 10, 40 m
    xo = np.arange(n + 1) * DX  # the same with the end point
    for lam, want in ((10.0, 1.0), (2.0, 0.0), (40.0, 0.0)):
        for ext in ("periodic", "even", "odd"):
            # (one period for "periodic"; for "odd" a record from node to node)
            s = np.sin(2 * np.pi * (xo if ext == "odd" else x) / lam)
            d = d1_fft(s, ext=ext)
            # (A record's ends ring under a brick-wall band-pass: "even" is
            # checked where the comparison scores, 200 m in; "odd" is exact
            # for a sine with nodes at both ends.)
            inner = slice(800, -800) if ext == "even" else slice(None)
            err = np.abs(d[inner] - want * s[inner]).max()
            edge = np.abs(d[:100] - want * s[:100]).max()
            check(err < 2e-2 if ext == "even" else err < 1e-9,
                  f"FFT band-pass ({ext}): {lam:g} m sine {'passed' if want else 'removed'}, "
                  f"max error {err:.1e}"
                  + (f" beyond 200 m from the ends ({edge:.1e} in the first 25 m)" if ext == "even" else ""))
    # "odd" on what it is for: a smooth drift (a 0.3 m, 600 m wave and a slope,
    # no D1 content) with a 10 m, 0.1 mm ripple, from a random point to another.
    xs = x[137:9137]
    drift = 0.3 * np.sin(2 * np.pi * xs / 600.0 + 0.7) + 1e-3 * xs
    ripple = 1e-4 * np.sin(2 * np.pi * xs / 10.0 + 0.4)
    e_odd = np.abs(d1_fft(drift + ripple, ext="odd") - ripple)
    e_even = np.abs(d1_fft(drift + ripple, ext="even") - ripple)
    check(e_odd.max() < 1.5e-4 and e_odd[800:-800].max() < 1e-5,
          f"FFT band-pass (odd) of a 0.3 m drift plus a 0.1 mm ripple: the ripple within "
          f"{e_odd.max() * 1e3:.3f} mm ends included, {e_odd[800:-800].max() * 1e3:.4f} mm "
          f"beyond 200 m (even: {e_even.max() * 1e3:.2f} and {e_even[800:-800].max() * 1e3:.3f} mm)")
    # Section statistics of a sine: std A/sqrt(2) over whole periods; peak A
    # where a crest is on the grid, A cos(pi dx / lam) where crests fall mid-step.
    a, lam = 2e-3, 10.0
    s = a * np.sin(2 * np.pi * (x + 0.5 * DX) / lam)
    st = section_stats(x, s, 100.0, 100.0)
    want = a * math.cos(np.pi * DX / lam)
    check(abs(st[1] - a / math.sqrt(2)) < 1e-12 and abs(st[0] - want) < 1e-15,
          f"100 m section of a 10 m sine, crests between samples: std {st[1]:.6e} "
          f"(A/sqrt2 {a / math.sqrt(2):.6e}), peak {st[0]:.6e} (A cos(pi dx/lambda) {want:.6e})")
    s = a * np.sin(2 * np.pi * x / lam)  # crests on the grid: peak exactly A
    st = section_stats(x, s, 25.0, 25.0)
    check(abs(st[0] - a) < 1e-15 and st[2] == 100, f"25 m section of a sine with crests on the grid: peak {st[0]:.6e}")
    st = section_stats(x, s, 0.0, 200.0)
    check(abs(st[1] - a / math.sqrt(2)) < 1e-12, f"200 m section std {st[1]:.6e}")
    # Generated profiles against their spectra, octave bands 2-64 m.
    for track in TRACKS:
        xg, z = generate(track, 1)
        f, p = welch(z[:-1], DX, 1024)
        omega = 2 * np.pi * f
        ratios = []
        for lo in (2.0, 4.0, 8.0, 16.0, 32.0):
            m = (f >= 1 / (2 * lo)) & (f < 1 / lo)
            ratios.append(np.mean(p[m] / (2 * np.pi)) / np.mean(psd(track, omega[m])))
        check(all(1 / 1.5 <= q <= 1.5 for q in ratios) and np.abs(z).max() < LIMIT_M,
              f"{track}: Welch PSD / formula in octaves 2-4 ... 32-64 m: "
              + ", ".join(f"{q:.2f}" for q in ratios) + f"; |z| max {np.abs(z).max() * 1e3:.1f} mm")
    # A periodic profile's FFT D1 equals the sum of its in-band cosines.
    xg, z = generate("fra:5", 3, 600.0)
    d = truth_d1(z)
    check(abs(d[0] - d[-1]) < 1e-15 and np.isfinite(d).all(), "truth D1 of a generated profile is periodic")
    # The diagnostic causal filter: the band-centre group delay railmon documents
    # (about 1.48 m) and a gain of about 1 at the centre wavelength.
    xx = np.arange(40000) * DX
    lam_c = math.sqrt(BAND_M[0] * BAND_M[1])
    ref, delay = causal_d1_reference(np.sin(2 * np.pi * xx / lam_c))
    gain = np.abs(ref[20000:]).max()
    check(abs(delay - 1.48) < 0.01 and abs(gain - 1) < 0.02,
          f"diagnostic causal Butterworth: group delay at {lam_c:.2f} m {delay:.3f} m (railmon "
          f"documents 1.48 m), gain there {gain:.4f}")
    # The bridge detector drops a straight line between two stretches.
    xe = np.arange(400) * DX
    ye = np.sin(xe / 3.0) * 1e-3
    ye[200:240] = np.linspace(ye[199], 5e-3, 42)[1:-1]
    ye[240:] += 5e-3 - ye[240]
    st = stretches(xe, ye, [xe[199] + 0.1])
    check(st and st[0] == (0, 200) and st[1] == (241, 400), f"stretches split at a reset's bridge: {st}")
    return ok


# ---------------------------------------------------------------- table
def fmt(v, spec):
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)


def nanmax(v):
    v = [x for x in v if not (isinstance(x, float) and math.isnan(x))]
    return max(v) if v else float("nan")


def nanmin(v):
    v = [x for x in v if not (isinstance(x, float) and math.isnan(x))]
    return min(v) if v else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--self-test", action="store_true", help="check the yardstick, no railmon")
    ap.add_argument("--quick", action="store_true",
                    help="a small grid: FRA 5 and German high, 40 and 70 km/h, mismatch 0, "
                         "stops none and 300:10, one seed")
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--length", type=float, default=3000.0, help="track length, m")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--keep", help="copy each run's output directory here")
    a = ap.parse_args()
    if a.self_test:
        sys.exit(0 if self_test() else 1)
    tracks, speeds, mismatches, stops_l, seeds = TRACKS, SPEEDS, MISMATCHES, STOPS, a.seeds
    if a.quick:
        tracks, speeds, mismatches, stops_l, seeds = ["fra:5", "german:high"], [40, 70], [0], [None, "300:10"], 1
    if not os.path.exists(binary()):
        sys.exit(f"no railmon binary at {binary()}: set $RAILMON or cargo build --release -p railmon-sim")
    tmp = tempfile.mkdtemp(prefix="railmon-tq-tracks-")
    t_start = time.time()
    try:
        files = {}
        for track in tracks:
            for seed in range(1, seeds + 1):
                x, z = generate(track, seed, a.length)
                path = os.path.join(tmp, f"{track.replace(':', '-')}-seed{seed}.csv")
                write_track(path, track, seed, x, z)
                files[(track, seed)] = path
        length_m = x[-1] - x[0]
        if a.keep:
            os.makedirs(a.keep, exist_ok=True)
            for p in files.values():
                shutil.copy(p, a.keep)
        cases = [(t, v, m, st) for t in tracks for v in speeds for m in mismatches for st in stops_l]
        jobs = [(t, v, m, s, st, files[(t, s)], length_m, a.keep)
                for (t, v, m, st) in cases if feasible(v, st) for s in range(1, seeds + 1)]
        results = {}
        with concurrent.futures.ProcessPoolExecutor(max_workers=max(1, a.jobs)) as pool:
            for job, r in pool.map(one_run, jobs):
                results[job[:5]] = r
        elapsed = time.time() - t_start
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    report(cases, seeds, results, length_m, elapsed, a)


COLUMNS = [  # key, heading, format, scale, worst is the lowest
    ("a_corr", "(a) D1 corr", ".4f", 1, True),
    ("a_rms", "(a) rms err %", ".1f", 100, False),
    ("a_peak100_mm", "(a) 100 m peak err mm", ".2f", 1, False),
    ("a_peak25_mm", "(a) 25 m peak err mm", ".2f", 1, False),
    ("a_std200", "(a) 200 m std err %", ".1f", 100, False),
    ("b_peak100_mm", "(b) 100 m peak err mm", ".2f", 1, False),
    ("b_peak25_mm", "(b) 25 m peak err mm", ".2f", 1, False),
    ("b_std200", "(b) 200 m std err %", ".1f", 100, False),
    ("ref_peak100_mm", "(b)'s filter alone: 100 m peak err mm", ".2f", 1, False),
    ("ref_std200", "(b)'s filter alone: 200 m std err %", ".1f", 100, False),
]
EXTRA = [  # in the worst-case lines only
    ("direct_corr", True), ("direct_rms", False), ("a_clean_corr", True), ("a_clean_rms", False), ("direct_peak100_mm", False),
    ("direct_std200", False), ("ref_peak25_mm", False),
    ("a_peak100_late_mm", False), ("a_peak25_late_mm", False), ("b_peak100_late_mm", False),
    ("b_peak25_late_mm", False), ("a_std200_late", False), ("b_std200_late", False),
    ("a_peak100_clean_mm", False), ("a_peak25_clean_mm", False), ("a_std200_clean", False),
    ("b_peak100_clean_mm", False), ("b_peak25_clean_mm", False), ("b_std200_clean", False),
    ("max_level_error_mm", False), ("max_level_jump_mm", False), ("bridged_m", False),
]


def report(cases, seeds, results, length_m, elapsed, a):
    print(f"Track quality against an independent yardstick (scripts/evaluate_track_quality.py): "
          f"{length_m:.0f} m tracks generated in numpy (sum of cosines, 1-120 m, seeds 1..{seeds}, "
          f"one per run seed); yardstick = D1 of the true profile by FFT (3-25 m, zero-phase); "
          f"railmon at `{binary()}`, `monitor` with the ADXL355 model at +-8 g. "
          "(a) estimator: the truth's D1 plus the FFT D1 of the estimation error "
          "(estimated_profile.csv minus the truth) per stretch between restarts, bridges left out; "
          f"correlation and r.m.s. error over the covered length without its first {SKIP_START_M:.0f} m "
          f"and last {SKIP_END_M:.0f} m. (b) the monitor's own section events (its zero-phase D1: "
          "EN 13848-1's ideal band-pass truncated at +-800 m, core/src/track/ideal_d1.rs; the "
          "monitor's 200 m sections, else two 100 m ones pooled). \"(b)'s filter alone\", for "
          "reference: the true profile through the causal Butterworth band-pass of the alerts "
          "that cannot wait (core/src/track/mod.rs, re-implemented here), same sections. "
          "Sections are the monitor's (its origin plus k x 25 m or 100 m, on the track's axis). "
          "Per row: min correlation and max errors over the seeds, events summed, resets max.\n")
    print("| track | km/h | mismatch % | stops | " + " | ".join(c[1] for c in COLUMNS)
          + " | sensor / suspension events | resets / stops |")
    print("|" + "---|" * (len(COLUMNS) + 6))
    worst = {"nostops": {}, "stops": {}}
    errors, notes = [], set()
    settling = zero_phase = runs = 0
    false_runs = []
    keys = [(c[0], c[4]) for c in COLUMNS] + EXTRA
    for (t, v, m, st) in cases:
        if not feasible(v, st):
            print(f"| {t} | {v} | {m} | {st} | not run: stops closer than twice the braking "
                  f"distance ({2 * braking_m(v):.0f} m at 1 m/s²), railmon refuses"
                  + " |" * (len(COLUMNS) + 1))
            continue
        rs = [results.get((t, v, m, s, st)) for s in range(1, seeds + 1)]
        errors += [(t, v, m, st, r and r.get("error")) for r in rs if r is None or "error" in r]
        rs = [r for r in rs if r and "error" not in r]
        if not rs:
            print(f"| {t} | {v} | {m} | {st or 'none'} | failed" + " |" * (len(COLUMNS) + 1))
            continue
        runs += len(rs)
        row = {k: (nanmin if low else nanmax)([r[k] for r in rs]) for k, low in keys}
        row["false"] = sum(r["sensor_faults"] + r["suspension_faults"] for r in rs)
        row["reset_excess"] = max(r["resets"] - r["stops"] for r in rs)
        sf = sum(r["sensor_faults"] for r in rs)
        su = sum(r["suspension_faults"] for r in rs)
        settling += sum(r["settling"] for r in rs)
        zero_phase += sum(r["zero_phase"] for r in rs)
        for r in rs:
            false_runs.extend(f"{t} {v} km/h mismatch {m} stops {st or 'none'} seed {r['seed']}: {f}"
                              for f in r["false_events"])
            if r["t0_events"]:
                notes.add("events at t = 0 besides the start-up filter_reset: " + ", ".join(r["t0_events"]))
            extra = [x for x in r["reset_reasons"] if x != "speed_range"]
            if extra:
                notes.add(f"{t} {v} km/h mismatch {m} stops {st}: resets for {', '.join(extra)}")
        cells = [fmt(row[k] * sc, f) for k, _, f, sc, _ in COLUMNS]
        print(f"| {t} | {v} | {m} | {st or 'none'} | " + " | ".join(cells)
              + f" | {sf} / {su} | {max(r['resets'] for r in rs)} / {rs[0]['stops']} |")
        sys.stdout.flush()
        w = worst["stops" if st else "nostops"]
        where = f"{t}, {v} km/h, mismatch {m} %, stops {st or 'none'}"
        for k, low in keys + [("false", False), ("reset_excess", False)]:
            val = row[k]
            if isinstance(val, float) and math.isnan(val):
                continue
            if k not in w or (val < w[k][0] if low else val > w[k][0]):
                w[k] = (val, where)
    print()
    for name, w in (("without stops", worst["nostops"]), ("with stops", worst["stops"])):
        if not w:
            continue

        def g(k, f, sc=1, unit=""):
            if k not in w:
                return "-"
            return f"{fmt(sc * w[k][0], f)}{unit} ({w[k][1]})"

        tg = TARGETS
        print(f"- Worst case {name}, (a) the estimator: D1 correlation {g('a_corr', '.4f')} "
              f"[target >= {tg['corr']}]; r.m.s. error {g('a_rms', '.1f', 100, ' %')} "
              f"[<= {100 * tg['rms']:.0f} %]; 100 m section peak error {g('a_peak100_mm', '.2f', 1, ' mm')} "
              f"[<= {tg['peak100_mm']:g} mm]; 25 m section peak error {g('a_peak25_mm', '.2f', 1, ' mm')}; "
              f"200 m standard deviation error {g('a_std200', '.1f', 100, ' %')} [<= {100 * tg['std200']:.0f} %]; "
              f"sections starting after the first {SKIP_START_M:.0f} m only: 100 m peak error "
              f"{g('a_peak100_late_mm', '.2f', 1, ' mm')}, 25 m {g('a_peak25_late_mm', '.2f', 1, ' mm')}, "
              f"200 m standard deviation {g('a_std200_late', '.1f', 100, ' %')}"
              + (f"; and of those, sections with no restart in them nor within 25 m: 100 m "
                 f"{g('a_peak100_clean_mm', '.2f', 1, ' mm')}, 25 m {g('a_peak25_clean_mm', '.2f', 1, ' mm')}, "
                 f"200 m standard deviation {g('a_std200_clean', '.1f', 100, ' %')}." if w is worst["stops"] else "."))
        print(f"- Worst case {name}, (b) the monitor's sections: 100 m section peak error "
              f"{g('b_peak100_mm', '.2f', 1, ' mm')} [<= {tg['peak100_mm']:g} mm]; 25 m section peak error "
              f"{g('b_peak25_mm', '.2f', 1, ' mm')}; 200 m standard deviation error "
              f"{g('b_std200', '.1f', 100, ' %')} [<= {100 * tg['std200']:.0f} %]; sections starting after "
              f"the first {SKIP_START_M:.0f} m only: 100 m peak error {g('b_peak100_late_mm', '.2f', 1, ' mm')}, "
              f"25 m {g('b_peak25_late_mm', '.2f', 1, ' mm')}, 200 m standard deviation "
              f"{g('b_std200_late', '.1f', 100, ' %')}"
              + (f"; and of those, sections with no restart in them nor within 25 m: 100 m "
                 f"{g('b_peak100_clean_mm', '.2f', 1, ' mm')}, 25 m {g('b_peak25_clean_mm', '.2f', 1, ' mm')}, "
                 f"200 m standard deviation {g('b_std200_clean', '.1f', 100, ' %')}." if w is worst["stops"] else "."))
        print(f"- Worst case {name}, (b)'s causal filter alone on the true profile: 100 m section peak "
              f"error {g('ref_peak100_mm', '.2f', 1, ' mm')}; 25 m {g('ref_peak25_mm', '.2f', 1, ' mm')}; "
              f"200 m standard deviation error {g('ref_std200', '.1f', 100, ' %')}.")
        print(f"- Worst case {name}, for reference, the estimate itself band-passed by FFT per stretch "
              f"(its ends ring, as any finite record's): D1 correlation {g('direct_corr', '.4f')}; "
              f"r.m.s. error {g('direct_rms', '.1f', 100, ' %')}; 100 m section peak error "
              f"{g('direct_peak100_mm', '.2f', 1, ' mm')}; 200 m standard deviation error "
              f"{g('direct_std200', '.1f', 100, ' %')}.")
        if w is worst["stops"]:
            print(f"- Worst case {name}, (a) without 10 m before and 35 m after each restart (its bridge "
                  f"and the estimator's resettling): D1 correlation {g('a_clean_corr', '.4f')}; r.m.s. "
                  f"error {g('a_clean_rms', '.1f', 100, ' %')}.")
        print(f"- Worst case {name}: false sensor or suspension events in one row {g('false', 'd')} [0]; "
              f"resets beyond one per stop {g('reset_excess', 'd')} [<= 0]; the estimate's level "
              f"off the truth by up to {g('max_level_error_mm', '.0f', 1, ' mm')}, jumping by up to "
              f"{g('max_level_jump_mm', '.0f', 1, ' mm')} over a restart; up to "
              f"{g('bridged_m', '.0f', 1, ' m')} a run bridged with no estimate.")
        print()
    print(f"{runs} runs in {elapsed / 60:.1f} min (--jobs {a.jobs}, {os.cpu_count()} cores); "
          f"section events flagged settling (left out): {settling}; flagged zero_phase: {zero_phase}.")
    print(f"False sensor or suspension events (the car and its sensor are healthy): {len(false_runs)}"
          + (" in all." if not false_runs else ":"))
    for f in false_runs:
        print(f"  - {f}")
    for n in sorted(notes):
        print(f"- Note: {n}.")
    for e in errors:
        print(f"- Failed run: {e}")


if __name__ == "__main__":
    if "--self-test" in sys.argv:
        main()
    else:
        with validation_table.recorded("track-quality"):
            main()
