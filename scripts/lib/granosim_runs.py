"""Helpers for the failure scripts (validate_table1, convergence_failure,
study_failure_stability): run granosim decks with --set overrides, cache the runs, read the
results, and small statistics and geometry (DESIGN.md 3.6, 8).

Runs are cached under out/failure_runs (GRANOSIM_RUN_CACHE): each run's folder is named by a
hash of its resolved deck (`granosim check`) and of the binary, so a change of the deck, of
an included fragment (for example decks/materials/silica.yaml), of an override or of the
binary runs it again, and a finished run is reused.
Random samples are built once per (sample keys) with `granosim sample` and loaded from HDF5
(bit-identical to building them in the run). Debian's /usr/bin/python3 (numpy, yaml).
"""
import concurrent.futures
import hashlib
import math
import os
import shutil
import subprocess
import sys
import threading
import time

import numpy as np
import yaml

import script_cli

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
# Shared run cache of the failure scripts (a run made by one script is reused by the others).
CACHE = os.environ.get("GRANOSIM_RUN_CACHE", os.path.join(ROOT, "out", "failure_runs"))
REFERENCE = os.path.join(os.path.dirname(ROOT), "shared", "reference", "andre2013.yaml")


def _numbers(node):
    """PyYAML (YAML 1.1) reads 50.0e6 as a string: convert such scalars to float."""
    if isinstance(node, dict):
        return {k: _numbers(v) for k, v in node.items()}
    if isinstance(node, list):
        return [_numbers(v) for v in node]
    if isinstance(node, str):
        try:
            return float(node)
        except ValueError:
            return node
    return node


def load_yaml(path):
    with open(path) as f:
        return _numbers(yaml.safe_load(f))


def reference():
    """The paper's target numbers: $GRANOSIM_REFERENCE, else ../shared/reference/andre2013.yaml
    beside the checkout, else shared/reference/ inside it, else the committed copy in
    tests/reference/ (a test checks that it equals the shared one)."""
    for path in (os.environ.get("GRANOSIM_REFERENCE", ""), REFERENCE,
                 os.path.join(ROOT, "shared", "reference", "andre2013.yaml"),
                 os.path.join(ROOT, "tests", "reference", "andre2013.yaml")):  # committed copy
        if path and os.path.exists(path):
            return load_yaml(path)
    sys.exit("granosim_runs: reference/andre2013.yaml not found (set GRANOSIM_REFERENCE)")


def binary(path=None):
    b = path or os.environ.get("GRANOSIM_BIN") or os.path.join(ROOT, "build", "granosim")
    if not (os.path.isfile(b) and os.access(b, os.X_OK)):
        sys.exit(f"granosim_runs: {b} is not an executable file: build it first "
                 "(cmake --build build --target granosim)")
    return b


def mean_std(values):
    """Mean and population standard deviation (the paper's Table 1 uses the population form:
    its tensile samples 53.3, 48.0, 48.3, 48.2 MPa give 2.2 MPa)."""
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        return math.nan, math.nan
    return float(v.mean()), float(v.std())


def linear_fit(x, y):
    """Least-squares y = a x + b; returns a, b and the coefficient of determination."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    a, b = np.polyfit(x, y, 1)
    res = y - (a * x + b)
    tot = ((y - y.mean()) ** 2).sum()
    r2 = 1.0 - (res ** 2).sum() / tot if tot > 0 else 1.0
    return float(a), float(b), float(r2)


class Run:
    """One finished run: its folder, summary (dict) and the CSV tables on demand."""

    def __init__(self, directory, cached):
        self.dir = directory
        self.cached = cached
        self.summary = load_yaml(os.path.join(directory, "summary.yaml"))

    def get(self, dotted, default=None):
        node = self.summary
        for k in dotted.split("."):
            if not isinstance(node, dict) or k not in node:
                return default
            node = node[k]
        return node

    @property
    def peak_stress(self):
        return float(self.get("test.peak_stress_Pa", math.nan))

    @property
    def failed(self):
        return bool(self.get("test.failed", False))

    @property
    def unstable(self):
        """The stability guard stopped the run (exit 3)."""
        return self.get("run.status") == "numerical_failure"

    @property
    def wall_time(self):
        return float(self.get("run.wall_time_s", math.nan))

    def table(self, name):
        """A CSV output as a structured numpy array (None if the file is missing or empty)."""
        path = os.path.join(self.dir, name)
        if not os.path.exists(path):
            return None
        with script_cli.reading(path):
            d = np.genfromtxt(path, delimiter=",", names=True)
        return np.atleast_1d(d) if d.size else None


class Runner:
    """Runs decks with overrides in a cache directory (default CACHE), `jobs` at a time."""

    def __init__(self, work=None, bin_path=None, threads=1, jobs=1, fresh=False, quiet=False):
        self.work = os.path.abspath(work or CACHE)
        self.bin = binary(bin_path)
        self.threads = threads
        self.jobs = max(1, jobs)
        self.fresh = fresh
        self.quiet = quiet
        self._lock = threading.Lock()
        self._sample_locks = {}
        with open(self.bin, "rb") as f:  # runs of another binary are not reused
            self._bin_key = hashlib.sha1(f.read()).hexdigest()
        os.makedirs(self.work, exist_ok=True)

    def log(self, msg):
        if not self.quiet:
            with self._lock:
                print(msg, flush=True)

    def _check(self, deck, sets):
        cmd = [self.bin, "check", deck]
        cmd += [a for k, v in sets.items() for a in ("--set", f"{k}={v}")]
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            sys.exit(f"granosim_runs: {' '.join(cmd)} failed:\n{p.stderr}")
        return p.stdout

    @staticmethod
    def _section(resolved, name):
        out, inside = [], False
        for line in resolved.splitlines():
            if not line.startswith(" "):
                inside = line.startswith(name + ":")
            if inside:
                out.append(line.split("#")[0].rstrip())
        return "\n".join(out)

    def _sample_file(self, deck, sets):
        """The cached HDF5 sample of a deck with source random (built once)."""
        text = self._bin_key + self._section(self._check(deck, sets), "sample")
        key = hashlib.sha1(text.encode()).hexdigest()[:16]
        d = os.path.join(self.work, "samples", key)
        f = os.path.join(d, "sample.h5")
        with self._lock:
            lock = self._sample_locks.setdefault(key, threading.Lock())
        with lock:
            if not os.path.exists(f):
                tmp = d + ".tmp"
                shutil.rmtree(tmp, ignore_errors=True)
                cmd = [self.bin, "sample", deck, "--out", tmp, "--threads", str(self.threads)]
                cmd += [a for k, v in sets.items() for a in ("--set", f"{k}={v}")]
                p = subprocess.run(cmd, capture_output=True, text=True)
                if p.returncode != 0:
                    script_cli.child_failed(
                        f"granosim_runs: {' '.join(cmd)} failed:\n{p.stdout}{p.stderr}", p.returncode)
                shutil.rmtree(d, ignore_errors=True)
                os.rename(tmp, d)
        return f

    def run(self, deck, sets=None, label="", allow_unstable=False):
        """Run DECK with the overrides `sets` (dict key -> value); returns a Run.

        A run that the stability guard stops (exit 3) ends the script, unless
        allow_unstable: then it is returned (Run.unstable), and cached like a finished one."""
        deck = os.path.abspath(deck)
        sets = dict(sets or {})
        resolved = self._check(deck, sets)
        if self._section(resolved, "sample").find("source: random") >= 0:
            path = self._sample_file(deck, sets)
            sets["sample.source"] = "file"
            sets["sample.file"] = path
        text = self._bin_key + self._check(deck, sets)
        key = hashlib.sha1(text.encode()).hexdigest()[:16]
        d = os.path.join(self.work, "runs", key)
        if not self.fresh and os.path.exists(os.path.join(d, "summary.yaml")):
            r = Run(d, True)
            if r.get("run.status") == "ok" or (allow_unstable and r.unstable):
                self.log(f"  {label}: cached ({d})")
                return r
        shutil.rmtree(d, ignore_errors=True)
        os.makedirs(d)
        cmd = [self.bin, "run", deck, "--out", d, "--threads", str(self.threads), "--quiet"]
        cmd += [a for k, v in sets.items() for a in ("--set", f"{k}={v}")]
        with open(os.path.join(d, "command.txt"), "w") as f:
            f.write(" ".join(cmd) + "\n")
        t0 = time.time()
        p = subprocess.run(cmd, capture_output=True, text=True)
        with open(os.path.join(d, "log.txt"), "w") as f:
            f.write(p.stdout + p.stderr)
        summary = os.path.join(d, "summary.yaml")
        if p.returncode == 3 and allow_unstable and os.path.exists(summary):
            r = Run(d, False)
            self.log(f"  {label}: unstable at step {r.get('run.steps')} (exit 3), "
                     f"{time.time() - t0:.0f} s wall")
            return r
        if p.returncode != 0 or not os.path.exists(summary):
            script_cli.child_failed(
                f"granosim_runs: run failed (exit {p.returncode}): {' '.join(cmd)}\n"
                f"{p.stdout[-2000:]}{p.stderr[-2000:]}", p.returncode if p.returncode else 1)
        r = Run(d, False)
        self.log(f"  {label}: {r.peak_stress / 1e6:.2f} MPa, failed {r.failed}, "
                 f"{r.get('run.steps')} steps, {time.time() - t0:.0f} s wall")
        return r

    def run_many(self, items, allow_unstable=False):
        """items: list of (deck, sets, label); returns the Runs in the same order."""
        def one(it):
            return self.run(*it, allow_unstable=allow_unstable)
        if self.jobs == 1:
            return [one(it) for it in items]
        with concurrent.futures.ThreadPoolExecutor(self.jobs) as ex:
            return list(ex.map(one, items))


# ---- torsion crack geometry -------------------------------------------------------------

def unrolled_surface(x, y, z, radius, shell, x_range=None):
    """The points in the lateral shell (centre radius >= radius - shell) within x_range,
    unrolled onto (x, s = theta * radius), s in [0, 2 pi radius)."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    z = np.asarray(z, float)
    keep = np.hypot(y, z) >= radius - shell
    if x_range is not None:
        keep &= (x >= x_range[0]) & (x <= x_range[1])
    s = np.mod(np.arctan2(z[keep], y[keep]), 2 * math.pi) * radius
    return x[keep], s


def helix_angle(x, y, z, radius, shell, x_range=None, width=None, step_deg=0.5):
    """Angle (deg, 0..90) between the torsion crack path and the cylinder axis.

    The critical elements of the lateral shell are unrolled onto the plane (x, s = theta R),
    where a helix is a straight line, repeated every 2 pi R along s. For each trial direction
    phi (angle to the x axis, -90..90 deg) the points' distances to a line of that direction,
    taken modulo the line spacing 2 pi R |cos phi| of the repeated helix, are scanned for the
    densest band of the given width (a Hough transform on the cylinder): the crack is the
    direction with the most points in one band, so secondary branches and scattered critical
    elements do not pull the fit. The band's points, unwrapped onto one turn, are then fitted
    by their principal direction. Returns (angle_deg, points_on_crack, points_in_shell);
    (nan, 0, n) with fewer than 5 points.
    """
    px, ps = unrolled_surface(x, y, z, radius, shell, x_range)
    n = px.size
    if n < 5:
        return math.nan, 0, int(n)
    period = 2 * math.pi * radius
    w = width if width is not None else shell
    best = (-1, 0.0, 0.0)
    for phi in np.radians(np.arange(-90.0 + step_deg, 90.0 + 1e-9, step_deg)):
        d = ps * math.cos(phi) - px * math.sin(phi)  # signed distance to a line through 0
        spacing = period * abs(math.cos(phi))
        if spacing > 4 * w:
            d = np.mod(d, spacing)
            r = np.sort(d)
            ext = np.concatenate([r, r + spacing])
        else:  # (nearly) circumferential: the repeated lines merge, no wrap
            r = np.sort(d)
            ext = r
        counts = np.searchsorted(ext, r + w, side="right") - np.arange(r.size)
        k = int(np.argmax(counts))
        if counts[k] > best[0]:
            best = (int(counts[k]), float(phi), float(r[k] + 0.5 * w))
    count, phi, centre = best
    # Unwrap each point onto the turn nearest to the band's line, keep the band, fit.
    u = np.array([math.cos(phi), math.sin(phi)])
    nrm = np.array([-math.sin(phi), math.cos(phi)])
    shift = np.zeros(n)
    if period * abs(math.cos(phi)) > 4 * w:
        d = ps * math.cos(phi) - px * math.sin(phi)
        m = np.round((centre - d) / (period * math.cos(phi)))
        shift = m * period
    pts = np.column_stack([px, ps + shift])
    dist = pts @ nrm - centre
    # The band's first point lies exactly half a width below its centre (the scan's window
    # starts there), and the unwrapping above reaches it by another sum: a relative 1e-9
    # keeps round-off from dropping it.
    band = np.abs(dist) <= 0.5 * w * (1.0 + 1e-9)
    p = pts[band]
    c = p.mean(axis=0)
    _, v = np.linalg.eigh(np.cov((p - c).T))
    direction = v[:, 1] if v[:, 1] @ u >= 0 else -v[:, 1]
    angle = math.degrees(math.atan2(abs(direction[1]), abs(direction[0])))
    return angle, int(band.sum()), int(n)


def figure(name, value, unit):
    print(f"figure {name} = {value} {unit}")
