#!/usr/bin/python3
"""Closed-form checks of the figures the study scripts compute (run by tests/test_cli.cpp):

- scripts/lib/granosim_runs.py: YAML number conversion, the Run accessors and tables, the
  resolved-deck section that keys the sample cache, the unrolled lateral surface;
- convergence_elastic: per-size means, sample standard deviations and errors (by_size), the
  fluctuation figure, and the figure lines of --plot-only on a hand-made convergence.csv;
- convergence_failure and study_failure_stability: their figure lines, with granosim_runs'
  Runner replaced by one that hands back runs of known peak stresses;
- stress_by_depth: the depth profile of hand-placed elements in a hand-made fields.h5, and the
  skin ratio figure over two samples;
- packing_profile: the voxel depth grids, the covered voxels of single spheres, and the figure
  lines of a sphere lattice that fills the interior and leaves the face layer empty;
- plot_fabric: the fabric tensor and its deviatoric norm, the folding of the directions;
- plot_indentation: CSV reading, summary look-ups, failure counts, the sample geometry from
  fields.h5, the crack points of a run and the points its cone is fitted on;
- sweep_indentation: the tolerance rule, the bias rule and the standard error of the mean.

Each failed check prints a line; the script exits 1 after any, and prints
"checks passed: N" when all hold.
"""
import contextlib
import csv
import io
import math
import os
import re
import shutil
import sys
import tempfile
import warnings

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from script_checks import check, finish, load  # noqa: E402
import granosim_runs as gr  # noqa: E402


def close(a, b, tol=1e-9):
    """a within a relative tol of b (absolute where b is 0)."""
    return (a is not None and b is not None and math.isfinite(a)
            and abs(a - b) <= tol * (abs(b) if b != 0 else 1.0))


def run_main(mod, argv):
    """mod.main() with argv, its stdout, and its figure lines as {name: (value text, unit)}."""
    out = io.StringIO()
    old = sys.argv
    sys.argv = [mod.__name__] + argv
    code = 0
    try:
        with contextlib.redirect_stdout(out), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            mod.main()
    except SystemExit as e:
        code = e.code
    finally:
        sys.argv = old
    text = out.getvalue()
    figs = {}
    for m in re.finditer(r"^figure (\S+) = (\S+) ?(.*)$", text, re.M):
        figs[m.group(1)] = (m.group(2), m.group(3).strip())
    return code, text, figs


def fig_value(figs, name):
    try:
        return float(figs[name][0])
    except (KeyError, ValueError):
        return None


class FakeRun(gr.Run):
    """A Run whose summary is given (no folder)."""

    def __init__(self, summary, directory=""):
        self.dir = directory
        self.cached = False
        self.summary = summary


class FakeRunner:
    """Stands in for granosim_runs.Runner: each (deck, sets, label) is answered by RESULT."""
    result = None
    seen = []

    def __init__(self, *args, **kwargs):
        pass

    def run_many(self, items, allow_unstable=False):
        out = []
        for deck, sets, label in items:
            FakeRunner.seen.append((os.path.basename(deck), dict(sets)))
            out.append(FakeRunner.result(os.path.basename(deck), sets))
        return out


work = tempfile.mkdtemp(prefix="granosim_test_figures_")
real_runner = gr.Runner
try:
    # ---- granosim_runs ------------------------------------------------------------------
    node = gr._numbers({"a": "50.0e6", "b": ["1e-3", "x", 2], "c": {"d": "MPa"}, "e": True})
    check(node == {"a": 50.0e6, "b": [1e-3, "x", 2], "c": {"d": "MPa"}, "e": True},
          f"_numbers converts YAML 1.1 number strings only: {node}")
    d = os.path.join(work, "run_a")
    os.makedirs(d)
    with open(os.path.join(d, "summary.yaml"), "w") as f:
        f.write("test:\n  peak_stress_Pa: 48.5e6\n  failed: true\n"
                "run:\n  status: numerical_failure\n  wall_time_s: 12.5\n  steps: 40\n")
    with open(os.path.join(d, "one.csv"), "w") as f:
        f.write("step,stress_Pa\n7,1.5e6\n")
    with open(os.path.join(d, "two.csv"), "w") as f:
        f.write("step,stress_Pa\n7,1.5e6\n9,2.5e6\n")
    with open(os.path.join(d, "empty.csv"), "w") as f:
        f.write("step,stress_Pa\n")
    r = gr.Run(d, True)
    check(r.peak_stress == 48.5e6 and r.failed is True and r.unstable is True
          and r.wall_time == 12.5 and r.get("run.steps") == 40 and r.cached is True,
          f"Run accessors: {r.peak_stress}, {r.failed}, {r.unstable}, {r.wall_time}")
    check(r.get("run.nothing", "dflt") == "dflt" and r.get("run.steps.deeper") is None
          and r.get("nothing") is None, "Run.get of missing keys gives the default")
    t1, t2 = r.table("one.csv"), r.table("two.csv")
    check(t1 is not None and t1.shape == (1,) and t1["stress_Pa"][-1] == 1.5e6
          and t2.shape == (2,) and list(t2["step"]) == [7.0, 9.0],
          "Run.table: a one-row table is an array of one row; columns by name")
    check(r.table("empty.csv") is None and r.table("none.csv") is None,
          "Run.table of a header-only or missing file is None")
    check(FakeRun({"run": {"status": "max_steps"}}).unstable is False and FakeRun({}).unstable is False,
          "Run.unstable only for run.status numerical_failure")
    with open(os.path.join(d, "summary.yaml"), "w") as f:
        f.write("run:\n  status: ok\n")
    r = gr.Run(d, False)
    check(math.isnan(r.peak_stress) and r.failed is False and r.unstable is False
          and math.isnan(r.wall_time), "Run accessors of an empty test section")

    resolved = ("sample:\n  source: random   # built\n  elements: 5\n"
                "samplex:\n  a: 1\ntest:\n  kind: tensile\n")
    check(gr.Runner._section(resolved, "sample") == "sample:\n  source: random\n  elements: 5",
          f"Runner._section: {gr.Runner._section(resolved, 'sample')!r}")
    check(gr.Runner._section(resolved, "test") == "test:\n  kind: tensile",
          "Runner._section of the last section")

    R = 2.0
    ang = np.array([0.0, 0.5 * math.pi, math.pi, 1.5 * math.pi, 0.25 * math.pi])
    rho = np.array([2.0, 1.5, 1.9, 1.0, 1.7])  # shell 0.5: rho >= 1.5 counts (1.5 itself too)
    x = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    px, ps = gr.unrolled_surface(x, rho * np.cos(ang), rho * np.sin(ang), R, 0.5)
    check(list(px) == [1.0, 2.0, 3.0, 5.0] and np.allclose(ps, R * ang[[0, 1, 2, 4]]),
          f"unrolled_surface keeps rho >= R - shell: x {px}, s {ps}")
    px, ps = gr.unrolled_surface(x, rho * np.cos(ang), rho * np.sin(ang), R, 0.5,
                                 x_range=(2.0, 3.0))
    check(list(px) == [2.0, 3.0], f"unrolled_surface x_range is inclusive: {px}")
    px, ps = gr.unrolled_surface([0.0], [0.0], [-2.0], R, 0.5)
    check(np.allclose(ps, [1.5 * math.pi * R]), f"unrolled_surface s in [0, 2 pi R): {ps}")

    # The run cache (Runner.run): a stand-in granosim that resolves a deck to its sample section
    # (source random unless overridden) and its overrides, builds samples and runs, and logs
    # each call. A run is keyed by the resolved deck and the binary; a random sample by its
    # resolved sample section and the binary.
    fake_bin = os.path.join(work, "fake_granosim")
    calls = os.path.join(work, "calls.txt")
    with open(fake_bin, "w") as f:
        f.write(f"""#!/usr/bin/python3
import os, sys
a = sys.argv[1:]
sets = dict(a[i + 1].split("=", 1) for i, x in enumerate(a) if x == "--set")
out = a[a.index("--out") + 1] if "--out" in a else None
with open({calls!r}, "a") as f:
    f.write(a[0] + " " + " ".join(f"{{k}}={{v}}" for k, v in sets.items()) + "\\n")
if a[0] == "check":
    print("sample:")
    print("  source: " + sets.pop("sample.source", "random") + "   # comment")
    print("  seed: " + sets.pop("sample.seed", "1"))
    print("  file: " + sets.pop("sample.file", "none"))
    print("deck: " + open(a[1]).read().strip())
    print("overrides:")
    for k, v in sorted(sets.items()):
        print("  " + k + ": " + v)
elif a[0] == "sample":
    os.makedirs(out)
    open(os.path.join(out, "sample.h5"), "w").close()
elif a[0] == "run":
    with open(os.path.join(out, "summary.yaml"), "w") as f:
        f.write("run:\\n  status: ok\\n  steps: 3\\ntest:\\n  peak_stress_Pa: 2.0e6\\n  failed: true\\n")
# binary version 1
""")
    os.chmod(fake_bin, 0o755)
    deck_a = os.path.join(work, "deck_a.yaml")
    with open(deck_a, "w") as f:
        f.write("kind_a")

    def n_calls(kind):
        with open(calls) as f:
            return sum(1 for line in f if line.split(" ")[0] == kind)
    cache = os.path.join(work, "cache")
    rn = gr.Runner(work=cache, bin_path=fake_bin, quiet=True)
    r1 = rn.run(deck_a, {"test.x": 1})
    check(not r1.cached and r1.peak_stress == 2e6 and n_calls("run") == 1 and n_calls("sample") == 1
          and os.path.dirname(r1.dir) == os.path.join(cache, "runs"),
          f"Runner.run: a first run builds its sample and runs ({r1.dir})")
    with open(os.path.join(r1.dir, "command.txt")) as f:
        cmd = f.read()
    check("--set sample.source=file" in cmd and "--set sample.file=" + os.path.join(cache, "samples") in cmd
          and "--set test.x=1" in cmd, f"Runner.run: the run loads the cached sample file: {cmd}")
    r2 = rn.run(deck_a, {"test.x": 1})
    check(r2.cached and r2.dir == r1.dir and n_calls("run") == 1 and n_calls("sample") == 1,
          "Runner.run: the same deck and overrides reuse the finished run")
    r3 = rn.run(deck_a, {"test.x": 2})
    check(not r3.cached and r3.dir != r1.dir and n_calls("run") == 2 and n_calls("sample") == 1,
          "Runner.run: another override runs again on the same cached sample")
    r4 = rn.run(deck_a, {"test.x": 1, "sample.seed": 5})
    check(not r4.cached and r4.dir not in (r1.dir, r3.dir) and n_calls("sample") == 2,
          "Runner.run: another sample seed builds another sample")
    with open(deck_a, "w") as f:
        f.write("kind_b")
    r5 = rn.run(deck_a, {"test.x": 1})
    check(not r5.cached and r5.dir not in (r1.dir, r3.dir, r4.dir) and n_calls("sample") == 2,
          "Runner.run: a changed deck runs again (its sample section unchanged: same sample)")
    with open(os.path.join(r5.dir, "summary.yaml"), "w") as f:
        f.write("run:\n  status: numerical_failure\n")
    r6 = rn.run(deck_a, {"test.x": 1})
    check(not r6.cached and r6.dir == r5.dir and n_calls("run") == 5,
          "Runner.run: a cached run that did not finish ok runs again")
    r7 = gr.Runner(work=cache, bin_path=fake_bin, quiet=True, fresh=True).run(deck_a, {"test.x": 1})
    check(not r7.cached and r7.dir == r5.dir and n_calls("run") == 6, "Runner.run: fresh runs again")
    f1 = rn.run(deck_a, {"sample.source": "file", "sample.file": "/given.h5"})
    check(not f1.cached and n_calls("sample") == 2 and n_calls("run") == 7, "Runner.run: a sample from a file is not built")
    with open(fake_bin, "a") as f:
        f.write("# binary version 2\n")
    r8 = gr.Runner(work=cache, bin_path=fake_bin, quiet=True).run(deck_a, {"test.x": 1})
    check(not r8.cached and r8.dir != r5.dir and n_calls("run") == 8 and n_calls("sample") == 3,
          "Runner.run: another binary builds the sample and runs again")
    f2 = gr.Runner(work=cache, bin_path=fake_bin, quiet=True).run(
        deck_a, {"sample.source": "file", "sample.file": "/given.h5"})
    check(not f2.cached and f2.dir != f1.dir and n_calls("sample") == 3,
          "Runner.run: another binary runs a deck with a sample file again (the run key holds "
          "the binary)")

    # ---- convergence_elastic --------------------------------------------------------------
    ce = load("convergence_elastic")
    E, NU = 72.5e9, 0.17

    def row(b, n, seed, e, nu, elements=None, wall=10.0):
        return {"bonding": b, "elements_requested": n, "elements": elements or n, "seed": seed,
                "young_modulus_Pa": e, "poisson_ratio": nu, "wall_time_s": wall,
                "run_wall_time_s": wall / 2, "steps": 100, "beams": 6 * n,
                "cardinal_mean": 12.0, "unconverged": 0, "beam_young_modulus_Pa": 95.9e9,
                "radius_ratio": 0.69, "calibrated": True}

    rows = [row("delaunay", 1000, 11, 70e9, 0.16, 990, 2.0), row("delaunay", 1000, 12, 74e9, 0.18, 1020, 4.0),
            row("delaunay", 10000, 11, 72e9, 0.17), row("delaunay", 10000, 12, 73e9, 0.17),
            row("delaunay", 20000, 11, 71e9, 0.165), row("delaunay", 20000, 12, 71e9, 0.171),
            row("delaunay", 2500, 11, 80e9, 0.20),
            row("contacts", 1000, 11, 60e9, 0.20), row("contacts", 1000, 12, 62e9, 0.20),
            row("contacts", 10000, 11, 65e9, 0.21), row("contacts", 10000, 12, 66e9, 0.23),
            row("contacts", 20000, 11, 64e9, 0.20), row("contacts", 20000, 12, 64e9, 0.22)]
    st = ce.by_size(rows, "delaunay", E, NU)
    check([s["elements"] for s in st] == [1000, 2500, 10000, 20000],
          f"by_size: one row per requested size, sorted: {[s['elements'] for s in st]}")
    s0 = st[0]
    check(close(s0["young_modulus_mean_Pa"], 72e9) and close(s0["young_modulus_std_Pa"], math.sqrt(8) * 1e9)
          and close(s0["poisson_ratio_mean"], 0.17) and close(s0["poisson_ratio_std"], math.sqrt(2) * 0.01)
          and s0["samples"] == 2 and close(s0["elements_mean"], 1005.0)
          and close(s0["wall_time_mean_s"], 3.0),
          f"by_size N=1000: means 72 GPa, 0.17, sample std sqrt(8) GPa, sqrt(2)/100, 1005 elements built: {s0}")
    check(close(s0["young_error_pct"], 100 * 0.5 / 72.5) and close(s0["poisson_error_pct"], 0.0, 1e-9),
          "by_size N=1000: errors |72 - 72.5|/72.5 and 0")
    s1 = st[1]
    check(s1["samples"] == 1 and s1["young_modulus_std_Pa"] == 0.0 and s1["poisson_ratio_std"] == 0.0
          and close(s1["young_error_pct"], 100 * 7.5 / 72.5) and close(s1["poisson_error_pct"], 100 * 0.03 / 0.17),
          "by_size of a single sample: std 0, errors 7.5/72.5 and 0.03/0.17")
    fe, m = ce.fluctuation(st, "young_modulus_mean_Pa", 10000)
    check(m == 2 and close(fe, 100 * 1.5e9 / 71.75e9),
          f"fluctuation over N >= 10000: (72.5 - 71)/71.75 = 2.09 %: {fe}, {m}")
    fe, m = ce.fluctuation(st, "young_modulus_mean_Pa", 2500)
    check(m == 3 and close(fe, 100 * 9e9 / ((80 + 72.5 + 71) * 1e9 / 3)),
          f"fluctuation over N >= 2500 counts 2500: {fe}, {m}")
    fe, m = ce.fluctuation(st, "young_modulus_mean_Pa", 50000)
    check(m == 0 and math.isnan(fe), "fluctuation with no size: (nan, 0)")

    out = os.path.join(work, "conv_elastic")
    os.makedirs(out)
    with open(os.path.join(out, "convergence.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=ce.FIELDS + ["calibrated"])
        w.writeheader()
        for r_ in rows:
            if r_["elements_requested"] != 2500:
                w.writerow({**r_, "calibrated": 1})
    code, text, figs = run_main(ce, ["--plot-only", "--out", out])
    check(code in (0, None), f"convergence_elastic --plot-only exit {code}:\n{text}")
    want = {"young_fluctuation_delaunay": 100 * 1.5 / 71.75,
            "poisson_fluctuation_delaunay": 100 * 0.002 / 0.169,
            "young_fluctuation_contacts": 100 * 1.5 / 64.75,
            "poisson_fluctuation_contacts": 100 * 0.01 / 0.215,
            "young_error_calibrated": 100 * 0.75 / 72.5,
            "poisson_error_calibrated": 100 * 0.001 / 0.17}
    for k, v in want.items():
        got = fig_value(figs, k)
        check(got is not None and abs(got - v) <= 0.0051 and figs[k][1] == "%",
              f"convergence_elastic figure {k} = {figs.get(k)}, expected {v:.3f} %")
    with open(os.path.join(out, "convergence_by_size.csv")) as f:
        by = list(csv.DictReader(f))
    check(len(by) == 6 and close(float(by[0]["young_modulus_std_Pa"]), math.sqrt(8) * 1e9, 1e-6),
          "convergence_by_size.csv: 6 rows, the sample std of N=1000")

    # ---- convergence_failure ---------------------------------------------------------------
    cf = load("convergence_failure")
    STRESS = {5000: (43e6, 44e6, 45e6), 10000: (48e6, 50e6, 52e6), 20000: (53e6, 54e6, 58e6)}

    def failure_run(deck, sets):
        n, s = sets["sample.elements"], sets["sample.seed"]
        return FakeRun({"test": {"peak_stress_Pa": STRESS[n][s - 1], "failed": True},
                        "sample": {"elements": n + s, "cardinal_mean": 12.0, "volume_fraction": 0.6},
                        "run": {"wall_time_s": 3.0, "status": "ok", "steps": 10}})
    FakeRunner.result, FakeRunner.seen = failure_run, []
    gr.Runner = FakeRunner
    code, text, figs = run_main(cf, ["--elements", "5000,10000,20000", "--seeds", "1,2,3",
                                     "--work", os.path.join(work, "conv_failure")])
    check(code in (0, None), f"convergence_failure exit {code}:\n{text}")
    want = {"failure_stress_5000": 44.0, "failure_stress_10000": 50.0, "failure_stress_20000": 55.0,
            "failure_stress_spread_5000": math.sqrt(2 / 3), "failure_stress_spread_10000": math.sqrt(8 / 3),
            "failure_stress_spread_20000": math.sqrt(14 / 3), "failure_stress_drift": 12.0}
    for k, v in want.items():
        got = fig_value(figs, k)
        check(got is not None and abs(got - v) <= 0.0051 * (10 if k.endswith("drift") else 1),
              f"convergence_failure figure {k} = {figs.get(k)}, expected {v:.3f} "
              "(population std; drift max |mean - mean(10000)| / mean(10000))")
    grips = {s["sample.elements"]: s["test.grip_thickness"] for _, s in FakeRunner.seen}
    check(close(float(grips[5000]), 2e-6 * 2 ** (1 / 3), 1e-5) and close(float(grips[10000]), 2e-6, 1e-9)
          and close(float(grips[20000]), 2e-6 / 2 ** (1 / 3), 1e-5),
          f"convergence_failure grips 2 um x (10000/N)^(1/3): {grips}")
    with open(os.path.join(work, "conv_failure", "convergence_failure.csv")) as f:
        lines = f.read().split("\n")
    check(lines[1].split(",")[:4] == ["5000", "5001", "1", "43000000"],
          f"convergence_failure.csv first row: {lines[1]}")

    # ---- study_failure_stability -----------------------------------------------------------
    sfs = load("study_failure_stability")
    RATE = {3e3: 40e6, 1e4: 50e6, 3e4: 55e6, 1e5: 60e6}
    DAMP = {1e4: {"none": 60e6, "local 0.3": 55e6, "local 0.7": 50e6, "beta 3": 45e6},
            3e3: {"none": 44e6, "local 0.3": 42e6, "local 0.7": 40e6, "beta 3": 38e6}}
    BASE = {"tensile.yaml": 50e6, "bending.yaml": 100e6, "torsion.yaml": 200e6}
    BIAS = {0.1: {}, 0.25: {"tensile.yaml": 0.02, "bending.yaml": -0.03, "torsion.yaml": 0.01},
            0.35: {"tensile.yaml": 0.005}, 0.45: {}, 0.55: {}}
    UNSTABLE = {(0.45, "bending.yaml", 22), (0.55, "tensile.yaml", 21)}
    RANKINE = {"tensile.yaml": 50e6, "bending.yaml": 70e6, "torsion.yaml": 35e6}
    rankine_thresholds = []

    def stability_run(deck, sets):
        off = -1e6 if sets["sample.seed"] == 21 else 1e6
        run = {"status": "ok", "wall_time_s": 2.0, "steps": 10}
        if sets.get("failure.criterion") == "rankine":
            thr = float(sets["failure.rankine_threshold"])
            if deck == "tensile.yaml" and thr in (100e6, 150e6):
                p = 0.5 * thr - 20e6 + off
            else:
                rankine_thresholds.append(thr)
                p = RANKINE[deck] + off
        elif "integrator.safety" in sets:
            sf = sets["integrator.safety"]
            if (sf, deck, sets["sample.seed"]) in UNSTABLE:
                return FakeRun({"run": {"status": "numerical_failure", "steps": 5}})
            p = BASE[deck] * (1 + BIAS[sf].get(deck, 0.0)) + off
            if sf == 0.35 and deck == "tensile.yaml" and sets["sample.seed"] == 22:
                p += 1e6  # paired differences 0.25 and 1.25 MPa: mean 0.75, standard error 0.5
        elif "integrator.damping" in sets:
            dmp = sets["integrator.damping"]
            name = {"none": "none", "beta": "beta 3"}.get(dmp) or f"local {sets['integrator.alpha']:g}"
            p = DAMP[sets["test.strain_rate"]][name] + off
        elif "test.strain_rate" in sets:
            p = RATE[sets["test.strain_rate"]] + off
        else:
            p = BASE[deck] + off
        return FakeRun({"test": {"peak_stress_Pa": p, "failed": True}, "run": run})
    FakeRunner.result, FakeRunner.seen = stability_run, []
    code, text, figs = run_main(sfs, ["--safeties", "0.25,0.1,0.35,0.45,0.55",
                                      "--work", os.path.join(work, "stability")])
    check(code in (0, None), f"study_failure_stability exit {code}:\n{text}")
    want = {"rate_effect": 25.0, "damping_effect": 30.0, "damping_effect_3e3": 15.0,
            "time_step_bias": 3.0, "time_step_unstable": 0.45, "rankine_threshold": 140.0,
            "rankine_tensile": 50.0, "rankine_bending": 70.0, "rankine_torsion": 35.0}
    for k, v in want.items():
        got = fig_value(figs, k)
        check(got is not None and abs(got - v) <= 0.011,
              f"study_failure_stability figure {k} = {figs.get(k)}, expected {v}")
    check(rankine_thresholds and all(close(t, 140e6, 1e-6) for t in rankine_thresholds),
          f"study_failure_stability runs the decks at the fitted 140 MPa: {set(rankine_thresholds)}")
    # The time-step table: bending at 0.25 is 3.00 % below 0.1 on the same samples, its standard
    # error 0 (equal differences); at 0.45 one of two bending samples is unstable.
    check(re.search(r"^\s*bending\s+0\.25\s+2/2\s+97\.00\s+-3\.00 \+- 0\.00\s+-3\.00", text, re.M)
          is not None and re.search(r"^\s*bending\s+0\.45\s+1/2\s+unstable", text, re.M) is not None,
          "study_failure_stability time-step rows of bending (bias -3 %, 1/2 stable at 0.45)")
    check(re.search(r"^\s*tensile\s+0\.35\s+2/2\s+50\.75\s+\+0\.75 \+- 0\.50\s+\+1\.50", text, re.M)
          is not None, "study_failure_stability tensile at 0.35: bias +0.75 +- 0.50 MPa (sample std "
          "sqrt(0.5) over sqrt(2)), +1.50 %")
    code, text, figs = run_main(sfs, ["--safeties", "0.1,0.35", "--no-rankine", "--seeds", "21,22,23",
                                      "--work", os.path.join(work, "stability2")])
    # Three samples: tensile differences 0.25, 1.25, 0.25 MPa at 0.35 against 0.1, mean 7/12,
    # sample std sqrt(1/3), standard error 1/3; reference mean 151/3 MPa.
    check(re.search(r"^\s*tensile\s+0\.35\s+3/3\s+50\.92\s+\+0\.58 \+- 0\.33\s+\+1\.16", text, re.M)
          is not None, "study_failure_stability tensile at 0.35 over 3 samples: +0.58 +- 0.33 MPa, "
          "+1.16 % (standard error sample std / sqrt(3))")
    check(code in (0, None) and "time_step_bias" not in figs and figs.get("time_step_unstable", ("",))[0] == "none"
          and "rankine_threshold" not in figs,
          f"study_failure_stability without the decks' safety, stable, no rankine: {figs}")

    # ---- stress_by_depth -----------------------------------------------------------------
    import h5py
    sbd = load("stress_by_depth")
    RAD, LEN, SIG = 10e-6, 40e-6, 10e6

    def depth_run(name, skin):
        """Elements at (x, depth, angle, ratio); gauge x in (6, 34) um."""
        els = [(20e-6, 0.25e-6, 0.0, skin[0]), (10e-6, 0.3e-6, 1.0, skin[1]),
               (15e-6, 0.75e-6, 2.0, 0.4),
               (15e-6, 1.25e-6, 0.0, 0.35), (15e-6, 1.75e-6, 0.5, 0.35), (15e-6, 2.25e-6, 3.0, 0.35),
               (15e-6, 2.75e-6, 4.0, 0.35),
               (25e-6, 3.2e-6, 0.0, 0.28), (25e-6, 5.0e-6, 5.0, 0.30), (25e-6, 9.0e-6, 1.5, 0.32),
               # outside the gauge section (x <= 6 um or x >= 34 um): never counted
               (6e-6, 0.25e-6, 0.0, 100.0), (3e-6, 0.25e-6, 0.0, 100.0), (34e-6, 4e-6, 0.0, 100.0),
               (39e-6, 0.25e-6, 0.0, -100.0)]
        d = os.path.join(work, name)
        os.makedirs(d)
        pos = np.array([(x, (RAD - dp) * math.cos(a), (RAD - dp) * math.sin(a)) for x, dp, a, _ in els])
        ms = np.array([q * SIG for *_, q in els])
        with h5py.File(os.path.join(d, "fields.h5"), "w") as f:
            f.create_group("meta").attrs["deck"] = (f"sample:\n  radius: {RAD!r}\n  length: {LEN!r}\n")
            s0 = f.create_group("snapshots/000000")
            s0["position"] = pos
            s0["mean_stress"] = np.zeros(len(els))
            s1 = f.create_group("snapshots/000120")
            s1["position"] = pos
            s1["mean_stress"] = ms
        with open(os.path.join(d, "test.csv"), "w") as f:
            f.write(f"step,time_s,stress_Pa\n0,0,0\n60,5e-10,{1.2 * SIG!r}\n120,1e-9,{SIG!r}\n")
        with open(os.path.join(d, "summary.yaml"), "w") as f:
            f.write("run:\n  status: ok\n")
        return gr.Run(d, False)
    ra = depth_run("depth_a", (0.5, 0.7))
    rb = depth_run("depth_b", (0.9, 0.9))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sigma, prof = sbd.depth_profile(ra)
    check(sigma == SIG and len(prof) == 7, f"depth_profile: sigma {sigma} (the last row of test.csv), "
          f"{len(prof)} bins (0.5 um to 3 um)")
    want = [(0.0, 0.6, 0.1, 2), (0.5e-6, 0.4, 0.0, 1), (1.0e-6, 0.35, 0.0, 1), (1.5e-6, 0.35, 0.0, 1),
            (2.0e-6, 0.35, 0.0, 1), (2.5e-6, 0.35, 0.0, 1),
            (3.0e-6, 0.30, math.sqrt(0.0008 / 3), 3)]
    for (lo, mu, sd, n), got in zip(want, prof):
        check(close(got[0], lo, 1e-12) and close(got[1], mu, 1e-12) and close(got[2], sd, 1e-9)
              and got[3] == n,
              f"depth_profile bin {lo * 1e6:.1f} um: {got}, expected ({lo}, {mu}, {sd:.6f}, {n}) "
              "(gauge section strict, population std, deep bin open)")
    # Snapshot names are "%06lld": past step 999 999 they have 7 digits, and the last one
    # is the last in numeric order, not in text order.
    late = os.path.join(work, "depth_late")
    shutil.copytree(ra.dir, late)
    with h5py.File(os.path.join(ra.dir, "fields.h5"), "r") as src, \
            h5py.File(os.path.join(late, "fields.h5"), "w") as f:
        f.create_group("meta").attrs["deck"] = src["meta"].attrs["deck"]
        for name, scale in (("000000", 0.0), ("500000", 3.0), ("1000000", 1.0)):
            g = f.create_group("snapshots/" + name)
            g["position"] = src["snapshots/000120/position"][...]
            g["mean_stress"] = scale * src["snapshots/000120/mean_stress"][...]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        late_prof = sbd.depth_profile(gr.Run(late, False))[1]
    check(all(close(a[1], b[1], 1e-12) for a, b in zip(late_prof, prof)) and len(late_prof) == len(prof),
          "depth_profile reads snapshot 1000000, the last, not 500000")
    dirs = {21: ra, 22: rb}
    FakeRunner.result = lambda deck, sets: dirs[sets["sample.seed"]]
    code, text, figs = run_main(sbd, ["--factors", "1.5", "--seeds", "21,22", "--work",
                                      os.path.join(work, "sbd")])
    got = fig_value(figs, "skin_stress_ratio_1.5")
    check(code in (0, None) and got is not None and abs(got - 2.5) < 1e-3,
          f"stress_by_depth skin ratio over two samples: {figs}, expected (0.6 + 0.9)/2 / 0.3 = 2.5")
    check(re.search(r"^\s*0\.0 -  0\.5\s+0\.750\s+0\.050\s+4$", text, re.M) is not None
          and re.search(r"^\s*3\.0 -\s+0\.300\s+0\.016\s+6$", text, re.M) is not None,
          "stress_by_depth table: outer bin mean 0.75, std 0.05, 4 elements; bulk 0.3, 6")
    gr.Runner = real_runner

    # ---- packing_profile --------------------------------------------------------------------
    pp = load("packing_profile")
    depth, origin, step, vol = pp.depth_grid("box", (1.0, 2.0, 3.0), 0.0, 0.0, 0.5)
    check(depth.shape == (2, 4, 6) and np.allclose(step, 0.5) and close(vol, 6.0)
          and np.allclose(origin, 0.0) and close(depth[0, 0, 0], 0.25) and close(depth.max(), 0.25)
          and close(depth[1, 2, 3], 0.25),
          f"depth_grid box 1x2x3, h 0.5: {depth.shape}, step {step}, volume {vol}")
    depth, origin, step, vol = pp.depth_grid("box", (3.0, 3.0, 3.0), 0.0, 0.0, 0.4)
    check(depth.shape == (8, 8, 8) and np.allclose(step, 0.375) and close(depth.max(), 1.3125),
          f"depth_grid divides the box exactly (8 voxels of 0.375): {depth.shape}, {step}")
    depth, origin, step, vol = pp.depth_grid("cylinder", (0, 0, 0), 1.0, 4.0, 0.5)
    check(depth.shape == (8, 4, 4) and np.allclose(origin, [0.0, -1.0, -1.0]) and close(vol, 4 * math.pi)
          and close(depth[0, 1, 2], 0.25) and close(depth[3, 0, 0], 1.0 - math.hypot(0.75, 0.75))
          and close(depth[4, 1, 1], 1.0 - math.hypot(0.25, 0.25)),
          f"depth_grid cylinder r 1, L 4: {depth.shape}, origin {origin}, volume {vol}")
    shape, st_, og = (10, 10, 10), np.full(3, 0.1), np.zeros(3)
    counts = [int(pp.covered(np.array([c]), np.array([r_]), og, shape, st_).sum())
              for c, r_ in (((0.55, 0.55, 0.55), 0.105), ((0.55, 0.55, 0.55), 0.15),
                            ((0.05, 0.05, 0.05), 0.15), ((0.95, 0.95, 0.95), 0.15),
                            ((0.5, 0.5, 0.5), 0.06), ((0.5, 0.5, 0.5), 0.09))]
    check(counts == [7, 19, 7, 7, 0, 8],
          f"covered: voxel centres within r of a centre (1+6, 1+6+12, corners 1+3+3, none, 8): {counts}")
    # Exact binary values: voxels of 0.125, a sphere of radius 0.125 on a voxel centre reaches
    # its 6 face neighbours exactly (closed ball, the `<=` of covered): 7 voxels, symmetric.
    g3 = pp.covered(np.array([(0.6875, 0.6875, 0.6875)]), np.array([0.125]), og, shape, np.full(3, 0.125))
    check(int(g3.sum()) == 7 and g3[4, 5, 5] and g3[6, 5, 5] and g3[5, 6, 5] and g3[5, 5, 6],
          f"covered: a sphere of one voxel radius on a voxel centre covers it and its 6 face "
          f"neighbours: {int(g3.sum())}")
    g2 = pp.covered(np.array([(0.55, 0.55, 0.55), (0.65, 0.55, 0.55)]), np.array([0.105, 0.105]), og, shape, st_)
    check(int(g2.sum()) == 12 and g2[5, 5, 5] and g2[7, 5, 5] and not g2[8, 5, 5],
          f"covered: two overlapping spheres count their union (12 voxels): {int(g2.sum())}")
    # A lattice of spheres (r = d/2, spacing d/2: every point of [2.5 d, 7.5 d]^3 covered) in a
    # box of 10 d: the interior (deeper than 3 d) is full, the face layer (within 1 d) empty,
    # and the face layer holds 1 - 0.8^3 of the volume.
    d_ = 1e-6
    c1 = np.arange(2.5, 7.51, 0.5) * d_
    cx, cy, cz = np.meshgrid(c1, c1, c1, indexing="ij")
    pos = np.column_stack([cx.ravel(), cy.ravel(), cz.ravel()])
    h5 = os.path.join(work, "lattice.h5")
    with h5py.File(h5, "w") as f:
        f["position"] = pos
        f["radius"] = np.full(len(pos), 0.5 * d_)
        sh = f.create_dataset("shape", data=0)
        sh.attrs["kind"] = "box"
        sh.attrs["size"] = np.full(3, 10 * d_)
        sh.attrs["radius"] = 0.0
        sh.attrs["length"] = 0.0
    code, text, figs = run_main(pp, [h5, "--voxel", "0.1", "--bin", "0.3"])
    check(code in (0, None) and figs.get("face_layer_fraction", ("",))[0] == "0.0000"
          and figs.get("interior_fraction", ("",))[0] == "1.0000"
          and figs.get("face_layer_share", ("",))[0] == "0.4880",
          f"packing_profile lattice figures (0, 1, 1 - 0.8^3): {figs}\n{text}")
    check(f"sum of sphere volumes {1331 * math.pi / 6 / 1000:.4f}" in text,
          "packing_profile: sum of sphere volumes 1331 (pi/6) d^3 / (10 d)^3")
    table = re.findall(r"^\s+(\d+\.\d\d)-\s*(\d+\.\d\d)\s+(\d\.\d{3})\s+(\d\.\d{3})$", text, re.M)
    check(len(table) == 15 and table[0] == ("0.00", "0.30", f"{1 - 0.94 ** 3:.3f}", "0.000")
          and table[10] == ("3.00", "3.30", f"{(40 ** 3 - 34 ** 3) / 1e6:.3f}", "1.000")
          and table[14][:3] == ("4.20", "4.50", f"{(16 ** 3 - 10 ** 3) / 1e6:.3f}"),
          f"packing_profile depth table (15 bins of 1000 voxels or more): {table}")

    # A cylinder of radius 5 d and length 10 d with one sphere of diameter d on the axis: the
    # face layer (within 1 d of the faces) holds 1 - 4^2 8 / (5^2 10) = 0.488 of the volume
    # (up to the voxels' staircase), nothing of it is covered; the interior (deeper than 3 d,
    # a cylinder of radius 2 d and length 4 d) holds the sphere: (pi/6) / (16 pi) = 1/96.
    h5c = os.path.join(work, "cylinder.h5")
    with h5py.File(h5c, "w") as f:
        f["position"] = np.array([[5 * d_, 0.0, 0.0]])
        f["radius"] = np.array([0.5 * d_])
        sh = f.create_dataset("shape", data=0)
        sh.attrs["kind"] = "cylinder"
        sh.attrs["size"] = np.zeros(3)
        sh.attrs["radius"] = 5 * d_
        sh.attrs["length"] = 10 * d_
    code, text, figs = run_main(pp, [h5c, "--voxel", "0.1"])
    share, interior = fig_value(figs, "face_layer_share"), fig_value(figs, "interior_fraction")
    check(code in (0, None) and figs.get("face_layer_fraction", ("",))[0] == "0.0000"
          and share is not None and abs(share - 0.488) < 0.005
          and interior is not None and abs(interior - 1 / 96) < 0.0005,
          f"packing_profile cylinder figures (0, 0.488 of the inside voxels, 1/96): {figs}")
    check(f"sum of sphere volumes {1 / 1500:.4f}" in text,
          "packing_profile cylinder: sum of sphere volumes (pi/6) d^3 / (25 pi d^2 10 d)")

    code, text, figs = run_main(pp, [h5, "--voxel", "0.1", "--bin", "1.0"])
    table = re.findall(r"^\s+(\d+\.\d\d)-\s*(\d+\.\d\d)\s+(\d\.\d{3})\s+(\d\.\d{3})$", text, re.M)
    check(len(table) == 5 and table[0] == ("0.00", "1.00", "0.488", "0.000")
          and table[4] == ("4.00", "5.00", "0.008", "1.000"),
          f"packing_profile depth table in bins of 1 d: 5 bins, the deepest 20^3 voxels: {table}")

    # ---- plot_fabric ------------------------------------------------------------------------
    pf = load("plot_fabric")
    p = os.path.join(work, "beams.csv")
    with open(p, "w") as f:
        f.write("id,nx,ny,nz\n0,2,0,0\n1,0,-3,0\n2,0,0,0.5\n3,0,0,0\n4,1,-1,0\n")
    n = pf.read_directions(p)
    s2 = math.sqrt(0.5)
    check(n.shape == (4, 3) and np.allclose(n, [[1, 0, 0], [0, 1, 0], [0, 0, 1], [-s2, s2, 0]]),
          f"read_directions: unit length, zero dropped, folded onto n_y >= 0: {n.tolist()}")
    f_, dev = pf.fabric(np.eye(3))
    check(np.allclose(f_, np.eye(3) / 3) and abs(dev) < 1e-15, "fabric of the three axes: I/3, deviator 0")
    f_, dev = pf.fabric(np.array([[s2, s2, 0.0], [s2, s2, 0.0]]))
    check(np.allclose(f_, [[0.5, 0.5, 0], [0.5, 0.5, 0], [0, 0, 0]]) and close(dev, math.sqrt(2 / 3)),
          f"fabric of two beams along (1,1,0)/sqrt2: deviator sqrt(2/3): {dev}")
    f_, dev = pf.fabric(np.array([[1.0, 0, 0], [1.0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]]))
    check(np.allclose(f_, np.diag([0.5, 0.25, 0.25])) and close(dev, math.sqrt(1 / 36 + 2 / 144)),
          f"fabric of x, x, y, z: diag(1/2, 1/4, 1/4): {f_.tolist()}")
    p2 = os.path.join(work, "beams2.csv")
    with open(p2, "w") as f:
        f.write("nx,ny,nz\n1,1,0\n1,1,0\n")
    code, text, figs = run_main(pf, [p, p2, "--labels", "a", "b", "--out", os.path.join(work, "f.png"),
                                     "--bins", "4"])
    check(code in (0, None) and figs.get("fabric_deviator_a", ("",))[0] == f"{math.sqrt(2 / 576 + 1 / 144 + 2 / 64):.5f}"
          and figs.get("fabric_deviator_b", ("",))[0] == f"{math.sqrt(2 / 3):.5f}",
          f"plot_fabric figures of two files: {figs}")

    # ---- plot_indentation -------------------------------------------------------------------
    pi = load("plot_indentation")
    p = os.path.join(work, "ev.csv")
    with open(p, "w") as f:
        f.write("step,x_m,y_m,z_m\n")
    c = pi.read_csv(p)
    check(set(c) == {"step", "x_m", "y_m", "z_m"} and all(v.size == 0 for v in c.values()),
          "read_csv of a header-only file: empty columns")
    with open(p, "a") as f:
        f.write("10,1.0,2.0,3.0\n")
    c = pi.read_csv(p)
    check(c["step"].tolist() == [10.0] and c["z_m"].tolist() == [3.0], f"read_csv of one row: {c}")
    summ = {"a.b": 1.5, "a": {"b": 2.5, "c": "x"}, "indentation": {"e": "3.5e6"}}
    check(pi.nested(summ, "a.b") == 1.5 and pi.nested({"a": {"b": 2.5}}, "a.b") == 2.5
          and math.isnan(pi.nested(summ, "a.z")) and pi.nested(summ, "q", "n/a") == "n/a",
          "nested: flat dotted keys first, then nested maps, default otherwise")
    check(pi.num(summ, "indentation.e") == 3.5e6 and math.isnan(pi.num(summ, "a.c"))
          and math.isnan(pi.num(summ, "zz")), "num: numbers, nan for text or missing")
    curves = {"step": np.array([0.0, 10, 20, 30]), "critical_elements": np.array([0.0, 0, 3, 5]),
              "broken_beams": np.array([0.0, 1, 2, 2])}
    n_, lab = pi.failure_count(curves)
    check(lab == "critical elements" and n_.tolist() == [0, 0, 3, 5] and pi.first_failure_row(curves) == 2,
          "failure_count: critical elements when any; first failure row 2")
    curves["critical_elements"] = np.zeros(4)
    n_, lab = pi.failure_count(curves)
    check(lab == "broken beams" and pi.first_failure_row(curves) == 1,
          "failure_count: broken beams without critical elements; first row 1")
    curves = {"step": np.array([0.0, 10]), "critical_elements": np.zeros(2)}
    check(pi.first_failure_row(curves) == 2 and pi.failure_count(curves)[1] == "critical elements",
          "first_failure_row with no failure: the row count")
    gdir = os.path.join(work, "geom")
    os.makedirs(gdir)
    with h5py.File(os.path.join(gdir, "fields.h5"), "w") as f:
        g0 = f.create_group("snapshots/000000")
        g0["position"] = np.array([[0.0, 0.0, 0.0], [4.0, 2.0, 6.0]])
        g0["radius"] = np.array([1.0, 0.5])
        g1 = f.create_group("snapshots/000100")
        g1["position"] = np.array([[50.0, 50.0, 50.0], [60.0, 60.0, 60.0]])
        g1["radius"] = np.array([1.0, 0.5])
    geo = pi.sample_geometry(gdir)
    check(geo is not None and geo["top"] == 2.5 and geo["axis_x"] == 1.75 and geo["axis_z"] == 2.75
          and geo["lower"].tolist() == [-1.0, -1.0, -1.0] and geo["upper"].tolist() == [4.5, 2.5, 6.5]
          and geo["mean_radius"] == 0.75 and pi.sample_geometry(work) is None,
          f"sample_geometry of the first snapshot: {geo}")
    ev = {"critical_elements": {"step": np.array([10.0, 50, 60, 20, 30]), "x_m": np.array([0.5, 3, 4, 5, 0]),
                                "y_m": np.array([8.0, 6, 9, 4, 7]), "z_m": np.zeros(5)},
          "broken_beams": {"step": np.array([5.0]), "x_m": np.array([1.0]), "y_m": np.array([2.0]),
                           "z_m": np.array([3.0])}}
    pos, steps, name = pi.crack_points(ev, "auto")
    check(name == "critical elements" and pos.shape == (5, 3) and steps.tolist() == [10, 50, 60, 20, 30],
          "crack_points auto: the critical elements when there are any")
    pos, steps, name = pi.crack_points(ev, "broken")
    check(name.startswith("broken beams") and pos.tolist() == [[1.0, 2.0, 3.0]], "crack_points broken")
    ev2 = {"critical_elements": {"step": np.zeros(0), "x_m": np.zeros(0), "y_m": np.zeros(0),
                                 "z_m": np.zeros(0)}, "broken_beams": ev["broken_beams"]}
    check(pi.crack_points(ev2, "auto")[0].tolist() == [[1.0, 2.0, 3.0]]
          and pi.crack_points(ev2, "critical")[0].shape == (0, 3),
          "crack_points auto without critical elements: the broken beams")
    no_ev = {"critical_elements": ev2["critical_elements"],
             "broken_beams": {k: np.zeros(0) for k in ("step", "x_m", "y_m", "z_m")}}
    check(pi.empty_pattern_warning(ev2, "auto") is None
          and pi.empty_pattern_warning(ev2, "broken") is None
          and "no critical elements" in pi.empty_pattern_warning(ev2, "critical")
          and "no critical elements or broken beams" in pi.empty_pattern_warning(no_ev, "auto")
          and "no broken beams" in pi.empty_pattern_warning(no_ev, "broken")
          and pi.empty_pattern_warning({}, "auto") is not None
          and pi.empty_pattern_warning(ev, "critical") is None,
          "empty_pattern_warning: only when the points --points draws are missing (a rankine "
          "run's broken beams are a pattern)")
    summ = {"sample": {"radius_mean_m": 0.1},
            "indentation": {"critical_load_end_step": 50, "top_y_m": 10.0, "axis_x_m": 0.0,
                            "axis_z_m": 0.0, "critical_load_end_contact_radius_m": 1.0}}
    curves = {"step": np.array([0.0, 100.0]), "force_N": np.array([0.0, 1.0])}
    pos, steps, load_mN, sel, cone, axis, top, name = pi.cone_of_run(curves, summ, ev, None, "auto")
    check(sel.tolist() == [True, True, False, False, True] and top == 10.0 and axis == (0.0, 0.0)
          and np.allclose(load_mN, [100.0, 500.0, 600.0, 200.0, 300.0]) and cone["points_used"] == 1,
          f"cone_of_run: points up to P_f^max in the upper half (y >= 5), outside the contact "
          f"radius 1 for the fit (1 of 3), loads in mN: {sel.tolist()}, {load_mN}, {cone['points_used']}")
    geo2 = {"top": 10.0, "axis_x": 0.0, "axis_z": 0.0, "lower": np.array([0.0, 5.5, 0.0]),
            "upper": np.array([1.0, 10.0, 1.0]), "mean_radius": 0.1}
    sel = pi.cone_of_run(curves, summ, ev, geo2, "auto")[3]
    check(sel.tolist() == [True, False, False, False, False],
          f"cone_of_run with fields: the upper half above (top + bottom)/2 = 7.75: {sel.tolist()}")
    # The element radius of the cone rule: the summary's, else the first snapshot's mean.
    check(pi.mean_element_radius(summ, geo2) == 0.1
          and pi.mean_element_radius({"sample": {}}, {**geo2, "mean_radius": 0.3}) == 0.3
          and math.isnan(pi.mean_element_radius({}, None)),
          "mean_element_radius: the summary's, else the fields' mean, else nan")
    # An exact 30 deg cone (surface ring of diameter 10, 8 sectors of 50 points down to a
    # depth of 4 below a top at 10): found with the fields' mean radius when the summary has
    # none (with no radius at all the rule has no surface layer and no sector is fitted).
    phi = np.repeat((np.arange(8) + 0.5) * math.pi / 4 - math.pi, 50)
    sl = np.tile(np.linspace(0.0, 8.0, 50), 8)
    rho = 5.0 + sl * math.cos(math.radians(30.0))
    cone_ev = {"critical_elements": {"step": np.full(400, 10.0), "x_m": rho * np.cos(phi),
                                     "y_m": 10.0 - sl * math.sin(math.radians(30.0)),
                                     "z_m": rho * np.sin(phi)}}
    no_r = {"indentation": {"critical_load_end_step": 50, "critical_load_end_contact_radius_m": 1.0}}
    geo3 = {"top": 10.0, "axis_x": 0.0, "axis_z": 0.0, "lower": np.array([-20.0, 0.0, -20.0]),
            "upper": np.array([20.0, 10.0, 20.0]), "mean_radius": 0.25}
    cone = pi.cone_of_run(curves, no_r, cone_ev, geo3, "auto")[4]
    check(cone["sectors_used"] == 8 and close(cone["angle_deg"], 30.0, 1e-9),
          f"cone_of_run without the summary's radius: {cone['sectors_used']} sectors, "
          f"{cone['angle_deg']} deg (expected 8, 30)")

    # Loads not reached are nan: P_f^min at step -1; P_f^max and its cone before the cone
    # zone ended (a run stopped first: its largest load so far is no P_f^max).
    def run_summary(ended, start_step=10):
        return {"run": {"status": "interrupted", "stop_reason": "interrupted"},
                "indentation": {"critical_load_start_N": 0.02, "critical_load_start_step": start_step,
                                "critical_load_end_N": 0.09, "critical_load_end_step": 90,
                                "cone_zone_ended": ended,
                                "cone_at_critical_load_end": {"angle_deg": 33.0, "length_m": 2e-6}}}
    s_un = run_summary(0)
    note = pi.unreached_as_nan(s_un)
    ind = s_un["indentation"]
    check(note is not None and "P_f^max not reached" in note and "interrupted" in note
          and ind["critical_load_start_N"] == 0.02 and math.isnan(ind["critical_load_end_N"])
          and math.isnan(ind["critical_load_end_step"])
          and math.isnan(ind["cone_at_critical_load_end"]["angle_deg"]),
          f"unreached_as_nan before the cone zone ended: P_f^max and its cone nan ({note}, {ind})")
    s_end = run_summary(1)
    check(pi.unreached_as_nan(s_end) is None and s_end == run_summary(1),
          "unreached_as_nan after the cone zone ended: the summary as it was")
    s_none = run_summary(0, start_step=-1)
    pi.unreached_as_nan(s_none)
    check(math.isnan(s_none["indentation"]["critical_load_start_N"])
          and math.isnan(s_none["indentation"]["critical_load_start_step"]),
          "unreached_as_nan: P_f^min at step -1 (not reached) is nan")

    # validate_indentation's run cache (run_deck): a finished run is reused; a summary that
    # another run wrote into its folder since is not (a stand-in granosim writes the runs).
    fake = os.path.join(work, "fake_granosim")
    with open(fake, "w") as f:
        f.write("#!/bin/sh\ncase \"$1\" in\n  check) echo 'sample: {elements: 10}' ;;\n"
                "  run) while [ $# -gt 0 ]; do [ \"$1\" = --out ] && out=$2; shift; done\n"
                "       printf 'run:\\n  status: ok\\n  steps: 7\\n' > \"$out/summary.yaml\" ;;\n"
                "esac\n")
    os.chmod(fake, 0o755)
    vc = load("validate_indentation")
    cache_dir = os.path.join(work, "cache_run")
    quiet = lambda *a: None  # noqa: E731
    first = vc.run_deck(fake, "deck.yaml", cache_dir, log=quiet)
    again = vc.run_deck(fake, "deck.yaml", cache_dir, log=quiet)
    with open(os.path.join(cache_dir, "summary.yaml"), "w") as f:
        f.write("run:\n  status: ok\n  steps: 500\n")
    other = vc.run_deck(fake, "deck.yaml", cache_dir, log=quiet)
    check(not first[2] and again[2] and again[0]["run"]["steps"] == 7
          and not other[2] and other[0]["run"]["steps"] == 7,
          f"run_deck: reused {first[2]}, {again[2]}, {other[2]} (expected no, yes, no: the "
          f"summary another run wrote is not reused), steps {other[0]['run']['steps']}")
    # A key file of the one-line form (before the digest): valid while the summary is no
    # newer than it.
    key_file = os.path.join(cache_dir, "run_key.txt")
    summary_file = os.path.join(cache_dir, "summary.yaml")
    key = open(key_file).read().split()[0]
    with open(key_file, "w") as f:
        f.write(key + "\n")
    os.utime(summary_file, (1e9, 1e9))
    legacy_kept = vc.cached_run(key, key_file, summary_file)
    os.utime(summary_file, (4e9, 4e9))
    legacy_newer = vc.cached_run(key, key_file, summary_file)
    check(legacy_kept and not legacy_newer and not vc.cached_run("other", key_file, summary_file),
          f"cached_run of a one-line key file: {legacy_kept}, {legacy_newer} (expected yes while "
          "the summary is older, no once it is newer)")

    # ---- sweep_indentation --------------------------------------------------------------------
    sw = load("sweep_indentation")
    check(sw.within_tolerance(10, -10, 3) and sw.within_tolerance(-9.9, 0, -3)
          and not sw.within_tolerance(10.01, 0, 0) and not sw.within_tolerance(0, -10.01, 0)
          and not sw.within_tolerance(0, 0, 3.01) and not sw.within_tolerance(0, 0, -3.01),
          "within_tolerance: |dP| <= 10 % each, |dangle| <= 3 deg")
    b = {"dP_f_min_pct": (-9.0, 0.5), "dP_f_max_pct": (9.0, 1.0), "dangle_deg": (-2.5, 0.5)}
    check(sw.bias_within_tolerance(b), "bias_within_tolerance: |mean| + se on the edge passes")
    for k, v in (("dP_f_min_pct", (-9.0, 1.5)), ("dP_f_max_pct", (9.5, 0.6)), ("dangle_deg", (2.5, 0.6))):
        check(not sw.bias_within_tolerance({**b, k: v}), f"bias_within_tolerance: {k} {v} fails")
    check(sw.bias_within_tolerance({"dP_f_min_pct": (10.0, math.nan), "dP_f_max_pct": (-10.0, math.nan),
                                    "dangle_deg": (3.0, math.nan)}),
          "bias_within_tolerance: one sample (se nan) judged on its difference")
    m, se = sw.mean_se([1.0, 2.0, 3.0, 4.0])
    check(m == 2.5 and close(se, math.sqrt(5 / 12)), f"mean_se(1..4): 2.5, sqrt(5/12): {m}, {se}")
    m, se = sw.mean_se([7.0])
    check(m == 7.0 and math.isnan(se), "mean_se of one value: (value, nan)")

    # sweep_indentation's figure lines, with granosim's check and runs stood in for: the deck
    # at 1 m/s (seed 1, auto time step), velocities 0.3, 1, 3 on seeds 1 and 2, time steps x2
    # and x4. Against 0.3 m/s, 1 m/s is +4 % / +3 % / +1 deg on both samples (kept); 3 m/s has
    # P_f^max +11 % and +8 %: bias 9.5 +- 1.5 %, over 10 % with its standard error (not kept).
    # Time steps at 1 m/s against x1 (the 1 m/s runs): x2 P_f^min -5 % (kept), x3 +6 % (kept:
    # the largest; +10.2 % against 0.3 m/s and +11.6 % against x2, so it is judged against x1),
    # x4 unstable on seed 2, x8 on both (the smallest unstable: x4).
    import types
    VALUES = {(0.3, 1, 1): (0.100, 0.300, 30.0, 100.0), (0.3, 2, 1): (0.110, 0.330, 32.0, 120.0),
              (1.0, 1, 1): (0.104, 0.309, 31.0, 40.0), (1.0, 2, 1): (0.1144, 0.3399, 33.0, 40.0),
              (3.0, 1, 1): (0.100, 0.333, 30.0, 10.0), (3.0, 2, 1): (0.110, 0.3564, 32.0, 14.0),
              (1.0, 1, 2): (0.104 * 0.95, 0.309, 31.0, 25.0), (1.0, 2, 2): (0.1144 * 0.95, 0.3399, 33.0, 25.0),
              (1.0, 1, 3): (0.104 * 1.06, 0.309, 31.0, 20.0), (1.0, 2, 3): (0.1144 * 1.06, 0.3399, 33.0, 20.0),
              (1.0, 1, 4): (0.104, 0.309, 31.0, 10.0), (1.0, 2, 4): None,
              (1.0, 1, 8): None, (1.0, 2, 8): None}
    resolved_deck = ("sample:\n  elements: 10000\n  seed: 1\nintegrator:\n  alpha: 0.7\n"
                     "  time_step: auto\n  safety: 0.25\nindenter:\n  velocity: 1.0\n")

    def sweep_run(bin_path, deck, out_dir, overrides=(), threads=2, force=False, log=print,
                  allow_instability=False):
        o = dict(kv.split("=", 1) for kv in overrides)
        v = float(o["indenter.velocity"].split()[0])
        seed = int(o.get("sample.seed", 1))
        factor = round(float(o.get("integrator.safety", 0.25)) / 0.25)
        val = VALUES[(v, seed, factor)]
        run = {"status": "ok", "steps": 1000, "time_step_s": 1e-9 * factor,
               "stability_estimate_s": 4e-9, "wall_time_s": 1.0, "bond_steps_per_second": 1e8,
               "stop_reason": "max_steps"}
        if val is None:
            run["status"] = "numerical_failure"
            return {"run": run, "sample": {"beams": 100}}, 5.0, False
        pmin, pmax, angle, wall = val
        return ({"run": run, "sample": {"beams": 100},
                 "indentation": {"critical_load_start_N": pmin, "critical_load_end_N": pmax,
                                 "cone_zone_ended": 1, "hertz_band_share": 1.0,
                                 "cone_at_critical_load_end": {"angle_deg": angle, "angle_spread_deg": 1.0,
                                                               "length_m": 5e-6, "length_spread_m": 0.0,
                                                               "surface_diameter_m": 1e-5,
                                                               "surface_diameter_spread_m": 0.0}}},
                wall, False)
    sw.V.binary = lambda path=None: "granosim"
    sw.V.subprocess = types.SimpleNamespace(run=lambda *a, **k: types.SimpleNamespace(stdout=resolved_deck,
                                                                                   returncode=0))
    sw.V.run_deck = sweep_run
    code, text, figs = run_main(sw, ["--velocities", "0.3,1,3", "--seeds", "2", "--elements", "10000",
                                     "--time-steps", "2,3,4,8", "--out", os.path.join(work, "sweep")])
    want = {"sweep_fastest_velocity_kept": ("1", "m/s"), "sweep_speedup_kept": ("2.75", ""),
            "sweep_largest_time_step_kept": ("3e-09", "s"), "sweep_time_step_factor_kept": ("3", ""),
            "sweep_time_step_unstable": ("4e-09", "s")}
    for k, v in want.items():
        check(code in (0, None) and figs.get(k) == v,
              f"sweep_indentation figure {k} = {figs.get(k)}, expected {v}")
    check(re.search(r"^\s*3\s+2\s+12\s+105\.0\s+344\.7\s+31\.0\s+5\.00\s+\+0\.0 \+- 0\.0\s+"
                    r"\+9\.5 \+- 1\.5\s+\+0\.0 \+- 0\.0 no$", text, re.M) is not None,
          "sweep_indentation per-velocity row of 3 m/s: means over 2 samples, bias 9.5 +- 1.5 %, not kept")

    # --deck: the given deck is the one checked and run (at each velocity, no element-count
    # runs with --elements none); a deck that is not a file is refused before any run.
    check(sw.element_counts("none") == [] and sw.element_counts(" None ") == []
          and sw.element_counts("5000,20000") == [5000, 20000],
          "element_counts: 'none' is no runs, else positive counts")
    other_deck = os.path.join(work, "indentation_other.yaml")
    with open(other_deck, "w") as f:
        f.write("title: stand-in\n")
    checked, ran = [], []

    def deck_check(cmd, **k):
        checked.append(cmd[2])
        # granosim check applies --set (a stand-in for the one key used here)
        sets = [cmd[k + 1] for k in range(3, len(cmd) - 1) if cmd[k] == "--set"]
        text = resolved_deck
        for kv in sets:
            if kv.startswith("sample.elements="):
                text = text.replace("elements: 10000", "elements: " + kv.split("=", 1)[1])
        return types.SimpleNamespace(stdout=text, returncode=0)

    def deck_run(bin_path, deck, out_dir, overrides=(), *a, **k):
        ran.append((deck, out_dir, dict(kv.split("=", 1) for kv in overrides)))
        return sweep_run(bin_path, deck, out_dir, overrides, *a, **k)
    stand_ins = sw.V.subprocess, sw.V.run_deck  # restored after the --deck checks
    sw.V.subprocess = types.SimpleNamespace(run=deck_check)
    sw.V.run_deck = deck_run
    deck_out = os.path.join(work, "sweep_other")
    code, text, figs = run_main(sw, ["--deck", other_deck, "--velocities", "0.3,1", "--elements",
                                     "none", "--out", deck_out])
    check(code in (0, None) and checked == [other_deck] and len(ran) == 2
          and all(d == other_deck and o.startswith(deck_out) for d, o, _ in ran)
          and sorted(ov["indenter.velocity"] for _, _, ov in ran) == ["0.3 m/s", "1.0 m/s"]
          and figs.get("sweep_fastest_velocity_kept") == ("1", "m/s"),
          f"sweep_indentation --deck: the deck checked {checked}, runs {ran}, figures {figs}")
    # --set changes the base deck (the reference's and every run's element count here; fields
    # on), and the sweep's own keys come after it (the element-count runs keep their counts).
    ran.clear()
    checked.clear()
    code, text, figs = run_main(sw, ["--deck", other_deck, "--velocities", "1", "--elements",
                                     "2000,3000", "--element-velocity", "1", "--set", "sample.elements=3000", "--set",
                                     "output.fields=true", "--out", os.path.join(work, "sweep_set")])
    names = sorted(os.path.basename(o) for _, o, _ in ran)
    counts = sorted(int(ov["sample.elements"]) for _, _, ov in ran)
    check(code in (0, None) and checked == [other_deck] and names == ["v1_n2000", "v1_n3000"]
          and counts == [2000, 3000] and all(ov["output.fields"] == "true" for _, _, ov in ran),
          f"sweep_indentation --set sample.elements=3000: runs {names}, elements {counts} "
          f"(expected v1_n2000 and v1_n3000, the deck's 3000 run once)")
    ran.clear()
    code, text, figs = run_main(sw, ["--deck", os.path.join(work, "no_such.yaml"), "--out",
                                     os.path.join(work, "sweep_none")])
    # (sys.exit with the message: script_cli.run_main makes it exit 2, as the cli test pins.)
    check(isinstance(code, str) and "no_such.yaml: no such file" in code and not ran
          and not os.path.exists(os.path.join(work, "sweep_none")),
          f"sweep_indentation --deck with no such file: exit {code!r}, {len(ran)} runs")
    sw.V.subprocess, sw.V.run_deck = stand_ins

    # No run cracked (short runs: no critical load, no cone): every mean over the samples has a
    # nan standard error, and the chart still draws (matplotlib's errorbar raised StopIteration
    # on an all-nan yerr) and the figure lines say nan.
    def uncracked_run(bin_path, deck, out_dir, overrides=(), threads=2, force=False, log=print,
                      allow_instability=False):
        s, wall, reused = sweep_run(bin_path, deck, out_dir, overrides, threads, force, log,
                                    allow_instability)
        if "indentation" in s:
            s["indentation"] = {"hertz_band_share": 1.0}
        return s, wall, reused
    sw.V.run_deck = uncracked_run
    sweep_dir = os.path.join(work, "sweep_uncracked")
    code, text, figs = run_main(sw, ["--velocities", "0.3,1,3", "--seeds", "2", "--elements", "10000",
                                     "--time-steps", "2,3", "--out", sweep_dir])
    check(code in (0, None) and os.path.isfile(os.path.join(sweep_dir, "sweep.png")),
          f"sweep_indentation with no cracked run: exit {code}, sweep.png drawn")
    check(figs.get("sweep_fastest_velocity_kept") == ("nan", "m/s"),
          f"sweep_indentation with no cracked run: no velocity kept ({figs.get('sweep_fastest_velocity_kept')})")

    # Every script's --help opens with its docstring's whole first paragraph.
    import script_cli
    check(script_cli.description("A b\n  c d.\n\nMore.\n") == "A b c d.",
          "script_cli.description: the first paragraph on one line")
    cut = []
    for name in ("convergence_elastic", "convergence_failure", "fuzz_decks", "packing_profile",
                 "plot_fabric", "plot_indentation", "stress_by_depth", "study_failure_stability",
                 "sweep_indentation", "validate_indentation", "validate_table1"):
        mod = load(name)
        code, text, _ = run_main(mod, ["--help"])
        want = "".join(mod.__doc__.strip().split("\n\n")[0].split())
        if code != 0 or want not in "".join(text.split()):
            cut.append(name)
    check(not cut, f"--help shows the docstring's first paragraph whole: not in {cut}")

    # SIGTERM ends a script with 143 and kills the command it waits for (30 s of sleep here).
    import signal
    import subprocess
    import threading
    import time

    def sleeper():  # one command waited for in the main thread, one in a worker thread
        import concurrent.futures
        threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGTERM)).start()
        with concurrent.futures.ThreadPoolExecutor(1) as pool:
            pool.submit(subprocess.run, ["sleep", "30"])
            subprocess.run(["sleep", "30"])
    t0 = time.monotonic()
    try:
        script_cli.run_main(sleeper, "sleeper")
        code = 0
    except SystemExit as e:
        code = e.code
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
    waited = time.monotonic() - t0
    check(code == 143 and waited < 10.0,
          f"run_main on SIGTERM: exit {code} after {waited:.1f} s (expected 143, both children "
          "killed)")
    check([script_cli.positive_int(t) for t in ("1", "16")] == [1, 16],
          "positive_int of whole numbers >= 1")
    for bad in ("0", "-2", "1.5", "two"):
        try:
            script_cli.positive_int(bad)
            check(False, f"positive_int({bad!r}) did not refuse")
        except Exception as e:  # argparse.ArgumentTypeError
            check("whole number >= 1" in str(e), f"positive_int({bad!r}): {e}")
finally:
    gr.Runner = real_runner
    shutil.rmtree(work, ignore_errors=True)

finish()
