#!/usr/bin/env python3
"""How close can a board's section D1 come to the FFT yardstick of
scripts/evaluate_track_quality.py, given a PERFECT estimate of the rail?

The yardstick is the true profile's D1 by FFT over the whole 3 km record
(every bin outside 1/25-1/3 cycles/m zeroed): an ideal band-pass whose
impulse response decays only as 1/x. A board has to filter locally. This
study feeds the true profile itself (no estimator, no noise) to
  * forward-backward Butterworth band-passes (the board's zero-phase D1 is
    the order-2 one: a 2nd-order high-pass at 25 m and low-pass at 3 m),
    orders 2, 4 and 8 (scipy.signal.sosfiltfilt);
  * the same FFT brick-wall on a window of the section plus a margin M each
    side (line removed, Hann-tapered margins), M = 50-400 m;
  * the board's zero-phase D1 (core's track/ideal_d1.rs, written again
    here from its docs): LP(3 m) +-50 m under a Kaiser window (beta 5) at
    0.25 m, and u - LP(25 m) u under a Tukey window (a fifth of each end
    tapered) at 1 m, +-800 m, and the same at +-1200 m for comparison;
and reports, over the sections of each record away from its ends, the
largest 100 m section peak error (mm) and 200 m standard-deviation error
(%) against the yardstick: the floor any local D1 leaves before the
estimator adds its own error. Tracks and yardstick are the evaluation's.
Usage: python3 scripts/study_d1_yardstick.py [--seeds N]   (numpy, scipy)
What it prints also goes to docs/validation/d1-yardstick-table.md."""
import argparse
import sys

import numpy as np
from scipy import signal

import validation_table
from evaluate_track_quality import DX, TRACKS, generate, truth_d1

EDGE_M = 400.0  # sections within this of a record's ends are left out


def butterworth_fb(z, order):
    sos = np.vstack([
        signal.butter(order, 1 / 25.0, "highpass", fs=1 / DX, output="sos"),
        signal.butter(order, 1 / 3.0, "lowpass", fs=1 / DX, output="sos"),
    ])
    return signal.sosfiltfilt(sos, z)


def windowed_fft(z, margin_m, section_m=200.0):
    out = np.zeros_like(z)
    m, s = int(round(section_m / DX)), int(round(margin_m / DX))
    for a0 in range(0, len(z), m):
        a, b = max(0, a0 - s), min(len(z), a0 + m + s)
        seg = z[a:b].copy()
        t = np.arange(len(seg))
        seg -= np.polyval(np.polyfit(t, seg, 1), t)
        taper = min(s, len(seg) // 4)
        if taper > 0:
            r = 0.5 * (1 - np.cos(np.pi * np.arange(taper) / taper))
            seg[:taper] *= r
            seg[-taper:] *= r[::-1]
        spec = np.fft.rfft(seg, 2 * len(seg))
        f = np.fft.rfftfreq(2 * len(seg), DX)
        spec[(f < 1 / 25.0) | (f > 1 / 3.0)] = 0
        y = np.fft.irfft(spec, 2 * len(seg))[: len(seg)]
        out[a0:a0 + m] = y[a0 - a:a0 - a + min(m, len(z) - a0)]
    return out


def low_pass(fc, half, dx, window):
    """The ideal low-pass at fc cycles/m, +-half taps at dx m, windowed,
    summing to 1."""
    x = np.arange(-half, half + 1) * dx
    h = 2 * fc * np.sinc(2 * fc * x) * dx * window
    return h / h.sum()


def ideal_d1(z, long_half=800):
    """The board's two stages on a periodic record (the yardstick's)."""
    short = low_pass(1 / 3.0, 200, DX, np.kaiser(401, 5.0))
    taper = signal.windows.tukey(2 * long_half + 1, 0.2)
    long = low_pass(1 / 25.0, long_half, 4 * DX, taper)
    circular = lambda v, h: np.real(np.fft.ifft(np.fft.fft(v) * np.fft.fft(
        np.roll(np.pad(h, (0, len(v) - len(h))), -(len(h) // 2)))))
    u = circular(z, short)
    coarse = u[::4]
    d = coarse - circular(coarse, long)
    # Between the 1 m values: the board's windowed sinc (Kaiser beta 7, 16 taps).
    out = np.zeros(len(z))
    out[::4] = d
    for j in (1, 2, 3):
        t = np.arange(-7, 9) - j / 4.0
        w = np.sinc(t) * np.i0(7.0 * np.sqrt(np.clip(1 - (t / 8.5) ** 2, 0, None))) / np.i0(7.0)
        w /= w.sum()
        v = sum(wm * np.roll(d, -m) for wm, m in zip(w, range(-7, 9)))
        out[j::4] = v[:len(out[j::4])]
    return out


def errors(d, truth):
    """Largest 100 m peak error (mm) and 200 m std error (%), inner sections."""
    first, n = int(EDGE_M / DX), len(d)
    peak, std = 0.0, 0.0
    m = int(100 / DX)
    for a in range(first, n - first - m, m):
        peak = max(peak, abs(np.abs(d[a:a + m]).max() - np.abs(truth[a:a + m]).max()))
    m = int(200 / DX)
    for a in range(first, n - first - m, m):
        std = max(std, abs(d[a:a + m].std() / truth[a:a + m].std() - 1))
    return 1e3 * peak, 100 * std


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=2)
    a = ap.parse_args()
    methods = [("forward-backward Butterworth, order %d" % k, lambda z, k=k: butterworth_fb(z, k))
               for k in (2, 4, 8)]
    methods += [("FFT brick-wall, margin %d m" % m, lambda z, m=m: windowed_fft(z, m))
                for m in (50, 100, 200, 400)]
    methods += [("the board's ideal D1, +-%d m" % m, lambda z, m=m: ideal_d1(z, m))
                for m in (800, 1200)]
    lines = ["| method | " + " | ".join(TRACKS) + " |", "|---|" + "---|" * len(TRACKS)]
    print("Perfect estimate: largest 100 m peak error mm / 200 m std error % "
          f"over {a.seeds} seeds, sections {EDGE_M:g} m clear of the record's ends")
    worst = {}
    for name, f in methods:
        cells = []
        for track in TRACKS:
            pk, sd = 0.0, 0.0
            for seed in range(1, a.seeds + 1):
                _, z = generate(track, seed)
                p, s = errors(f(z), truth_d1(z))
                pk, sd = max(pk, p), max(sd, s)
            worst[(name, track)] = (pk, sd)
            cells.append(f"{pk:.2f} / {sd:.1f}")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
        print(lines[-1])
        sys.stdout.flush()
    validation_table.write("d1-yardstick", "\n".join(["Perfect estimate: largest 100 m peak error mm / 200 m "
                                      f"std error %, {a.seeds} seeds, sections {EDGE_M:g} m "
                                      "clear of the ends", ""] + lines))


if __name__ == "__main__":
    main()
