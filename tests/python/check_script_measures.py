#!/usr/bin/python3
"""Closed-form checks of the measures the validation scripts report (run by tests/test_cli.cpp):

- granosim_runs.helix_angle, the torsion crack's angle to the cylinder axis that
  scripts/validate_table1 reports against the paper's 45 deg (issue "Brittle fracture"), on
  points laid on known helices of the decks' cylinder, with scattered critical elements and a
  circumferential ring beside them;
- granosim_runs.mean_std (population form, the paper's Table 1) and linear_fit;
- validate_indentation's figures(): the units of the Table 5 row values; its deck choice;
- validate_table1's damage_onset on a hand-made run folder.

Each failed check prints a line; the script exits 1 after any, and prints
"checks passed: N" when all hold.
"""
import math
import os
import shutil
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from script_checks import check, finish, load  # noqa: E402
import granosim_runs as gr  # noqa: E402


# The torsion decks' cylinder (scripts/validate_table1: RADIUS, LENGTH, GRIP) and a shell of
# 2.5 mean radii for 10 000 elements (r = 0.56 um).
R, L, GRIP = 10e-6, 40e-6, 2e-6
SHELL = 2.5 * 0.56e-6
X_RANGE = (GRIP + 5 * 0.56e-6, L - GRIP - 5 * 0.56e-6)
rng = np.random.default_rng(7)


def on_surface(x, s, depth):
    """Cartesian points at arc length s around the axis, depth below the surface."""
    theta = s / R
    rho = R - depth
    return x, rho * np.cos(theta), rho * np.sin(theta)


def helix(alpha_deg, n, x0, s0, jitter):
    """n points along a helix at alpha_deg to the axis (the sign gives the hand), each moved
    across the crack line by up to +-jitter, at depths inside the shell."""
    a = math.radians(alpha_deg)
    t = np.linspace(0.0, (X_RANGE[1] - X_RANGE[0]) / max(abs(math.cos(a)), 0.2), n)
    across = rng.uniform(-jitter, jitter, n)
    x = x0 + t * math.cos(a) - across * math.sin(a)
    s = s0 + t * math.sin(a) + across * math.cos(a)
    keep = (x >= X_RANGE[0]) & (x <= X_RANGE[1])
    return on_surface(x[keep], s[keep], rng.uniform(0.0, 0.8 * SHELL, keep.sum()))


def line_distance(x, s, alpha_deg, x0, s0):
    """Distance in the unrolled plane from (x, s) to the helix line through (x0, s0), the
    nearest of its turns."""
    a = math.radians(alpha_deg)
    period = 2 * math.pi * R
    d = [np.abs((s + k * period - s0) * math.cos(a) - (x - x0) * math.sin(a)) for k in (-2, -1, 0, 1, 2)]
    return np.min(d, axis=0)


for alpha in (30.0, 45.0, 60.0, -45.0, -52.0):
    hx, hy, hz = helix(alpha, 120, X_RANGE[0], 3e-6, 0.2 * SHELL)
    # Scattered surface critical elements over the gauge section, none within two band
    # widths of the helix line, so that the band holds the helix points only.
    sx = rng.uniform(*X_RANGE, 200)
    ss = rng.uniform(0, 2 * math.pi * R, 200)
    far = line_distance(sx, ss, alpha, X_RANGE[0], 3e-6) > 2 * SHELL
    m = 25
    sx, sy, sz = on_surface(sx[far][:m], ss[far][:m], rng.uniform(0.0, 0.8 * SHELL, m))
    # Near misses: points 1.0-1.15 band widths beside the line, on both sides (the band holds
    # points within half a width of its centre line).
    a = math.radians(alpha)
    t = np.linspace(5e-6, 25e-6, 6)
    side = np.repeat([1.0, -1.0], 3) * rng.uniform(1.0, 1.15, 6) * SHELL
    nx, ny, nz = on_surface(X_RANGE[0] + t * math.cos(a) - side * math.sin(a),
                            3e-6 + t * math.sin(a) + side * math.cos(a), np.full(6, 0.4 * SHELL))
    # A ring at a grip's edge (the end effect validate_table1 leaves out with x_range), and
    # interior points below the shell: neither may count.
    ring_s = np.linspace(0.0, 2 * math.pi * R, 40, endpoint=False)
    rx, ry, rz = on_surface(np.full(40, GRIP + 0.5e-6), ring_s, 0.3 * SHELL)
    ix, iy, iz = on_surface(rng.uniform(*X_RANGE, 30), rng.uniform(0, 2 * math.pi * R, 30),
                            rng.uniform(1.5 * SHELL, 0.5 * R, 30))
    x = np.concatenate([hx, sx, nx, rx, ix])
    y = np.concatenate([hy, sy, ny, ry, iy])
    z = np.concatenate([hz, sz, nz, rz, iz])
    angle, on_crack, in_shell = gr.helix_angle(x, y, z, R, SHELL, x_range=X_RANGE)
    check(abs(angle - abs(alpha)) < 1.0,
          f"helix at {alpha} deg: measured {angle:.2f} deg (within 1 deg of {abs(alpha)})")
    check(in_shell == hx.size + m + 6, f"helix at {alpha} deg: {in_shell} points in the shell, "
          f"expected the {hx.size} helix, {m} scattered and 6 near-miss ones")
    check(on_crack == hx.size,
          f"helix at {alpha} deg: {on_crack} points on the band, expected the {hx.size} of "
          f"the helix")

# A helix that crosses s = 0 (where the unrolled surface is cut: half its points at s near
# 2 pi R, half near 0) and a shorter, straight branch at 20 deg: the helix, taken as one band
# across the cut, has the most points and is the crack.
hx, hy, hz = helix(45.0, 120, X_RANGE[0], -15e-6, 0.2 * SHELL)
bx, by, bz = helix(20.0, 80, X_RANGE[0], 25e-6, 0.2 * SHELL)
angle, on_crack, _ = gr.helix_angle(np.concatenate([hx, bx]), np.concatenate([hy, by]),
                                    np.concatenate([hz, bz]), R, SHELL, x_range=X_RANGE)
check(abs(angle - 45.0) < 1.0 and on_crack == hx.size,
      f"helix across s = 0 beside a branch: {angle:.2f} deg on {on_crack} points "
      f"(expected 45 deg on {hx.size})")

# Without x_range, the ring at the grip (40 points, more than a 30 deg helix of 25) is the
# densest band: the fit is circumferential, 90 deg, which is why the script cuts the grips.
hx, hy, hz = helix(30.0, 25, X_RANGE[0], 0.0, 0.1 * SHELL)
ring_s = np.linspace(0.0, 2 * math.pi * R, 40, endpoint=False)
rx, ry, rz = on_surface(np.full(40, GRIP + 0.5e-6), ring_s, 0.3 * SHELL)
angle, on_crack, _ = gr.helix_angle(np.concatenate([hx, rx]), np.concatenate([hy, ry]),
                                    np.concatenate([hz, rz]), R, SHELL)
check(abs(angle - 90.0) < 1.0 and on_crack == 40,
      f"ring without x_range: {angle:.2f} deg on {on_crack} points (expected 90 deg on 40)")

# Fewer than 5 points in the shell: no angle.
x, y, z = on_surface(np.linspace(10e-6, 20e-6, 4), np.zeros(4), np.zeros(4))
angle, on_crack, in_shell = gr.helix_angle(x, y, z, R, SHELL, x_range=X_RANGE)
check(math.isnan(angle) and on_crack == 0 and in_shell == 4,
      f"four points: ({angle}, {on_crack}, {in_shell}), expected (nan, 0, 4)")

# The paper's Table 1 tensile samples 53.3, 48.0, 48.3, 48.2 MPa: mean 49.45 MPa and the
# population standard deviation sqrt(19.81 / 4) = 2.225 MPa (the table's 2.2).
mu, sd = gr.mean_std([53.3, 48.0, 48.3, 48.2])
check(abs(mu - 49.45) < 1e-12 and abs(sd - math.sqrt(19.81 / 4)) < 1e-9,
      f"mean_std of Table 1 tensile: {mu}, {sd}")
mu, sd = gr.mean_std([])
check(math.isnan(mu) and math.isnan(sd), "mean_std of nothing is (nan, nan)")
a, b, r2 = gr.linear_fit([1.0, 2.0, 3.0, 4.0], [5.0, 7.0, 9.0, 11.0])
check(abs(a - 2.0) < 1e-12 and abs(b - 3.0) < 1e-12 and abs(r2 - 1.0) < 1e-12,
      f"linear_fit of y = 2x + 3: {a}, {b}, {r2}")
# y = x + (+1, -1, -1, +1) (residuals orthogonal to 1 and x): slope 1, intercept 0,
# R^2 = 1 - 4 / 9 (the squares about the mean 1.5 sum to 9).
a, b, r2 = gr.linear_fit([0.0, 1.0, 2.0, 3.0], [1.0, 0.0, 1.0, 4.0])
check(abs(a - 1.0) < 1e-12 and abs(b - 0.0) < 1e-12 and abs(r2 - 5.0 / 9.0) < 1e-12,
      f"linear_fit with residuals: {a}, {b}, {r2} (expected 1, 0, 5/9)")

# validate_indentation's figures: SI summary in, Table 5 units out.
vi = load("validate_indentation")
cone = {"angle_deg": 27.5, "angle_spread_deg": 2.0, "length_m": 8.1e-6,
        "length_spread_m": 0.5e-6, "surface_diameter_m": 13.5e-6,
        "surface_diameter_spread_m": 1.5e-6}
summary = {"indentation": {"critical_load_start_N": 0.095, "critical_load_end_N": 0.32,
                           "cone_zone_ended": 1,
                           "hertz_band_share": 0.9, "cone_at_critical_load_end": cone},
           "run": {"bond_steps_per_second": 2.0e8}}
f = vi.figures(summary, 12.5)
expected = {"critical_load_start": 95.0, "critical_load_end": 320.0, "cone_angle": 27.5,
            "cone_angle_spread": 2.0, "cone_length": 8.1, "cone_length_spread": 0.5,
            "surface_diameter": 13.5, "surface_diameter_spread": 1.5, "hertz_band_share": 90.0,
            "wall_time": 12.5, "ns_per_bond_step": 5.0}
for k, v in expected.items():
    check(k in f and abs(f[k] - v) <= 1e-9 * abs(v), f"figures()[{k}] = {f.get(k)}, expected {v}")
# A run stopped before the cone zone ended: its largest load so far is no P_f^max.
unended = {**summary, "indentation": {**summary["indentation"], "cone_zone_ended": 0}}
f = vi.figures(unended, 12.5)
check(f["critical_load_start"] == 95.0 and f["hertz_band_share"] == 90.0
      and all(math.isnan(f[k]) for k in ("critical_load_end", "cone_angle", "cone_angle_spread",
                                          "cone_length", "cone_length_spread", "surface_diameter",
                                          "surface_diameter_spread")),
      f"figures() before the cone zone ended: P_f^max and the cone nan, the rest kept: {f}")
f = vi.figures({"indentation": {"cone_at_critical_load_end": {"angle_deg": ".nan"}}}, 1.0)
check(all(math.isnan(f[k]) for k in expected if k != "wall_time"),
      "figures() of a run with no cone and no speed: every figure but the wall time is nan")

# validate_indentation's deck choice: the paper deck by default, --quick, or --deck (its run
# name drops "indentation_"); only the paper deck carries the 20-minute goal.
root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
paper_deck = os.path.join(root, "decks", "indentation_paper.yaml")
thick_deck = os.path.join(root, "decks", "indentation_thick.yaml")
check(vi.choose_deck(False, None) == (paper_deck, "paper", True),
      f"choose_deck default: {vi.choose_deck(False, None)}")
check(vi.choose_deck(True, None)[1:] == ("quick", False),
      f"choose_deck --quick: {vi.choose_deck(True, None)}")
check(vi.choose_deck(False, thick_deck) == (thick_deck, "thick", False),
      f"choose_deck --deck thick: {vi.choose_deck(False, thick_deck)}")
check(vi.choose_deck(False, paper_deck)[2], "choose_deck --deck of the paper deck is the paper's")
for bad in ((True, thick_deck), (False, os.path.join(root, "decks", "no_such_deck.yaml"))):
    try:
        vi.choose_deck(*bad)
        check(False, f"choose_deck{bad} did not refuse")
    except ValueError as e:
        check("--deck" in str(e), f"choose_deck{bad}: message {e}")

# validate_table1's damage onset on a hand-made run folder: the stress rises 1 MPa per step
# to its peak at step 80, then drops; the first critical element (step 35) comes at 35 MPa;
# of the 5 critical elements up to the peak, 2 lie within 1.5 mean radii of the surface.
vt = load("validate_table1")
run_dir = tempfile.mkdtemp(prefix="granosim_test_onset_")
try:
    with open(os.path.join(run_dir, "summary.yaml"), "w") as f:
        f.write("sample:\n  radius_mean_m: 0.5e-6\ntest:\n  peak_stress_Pa: 80.0e6\n")
    with open(os.path.join(run_dir, "test.csv"), "w") as f:
        f.write("step,time_s,stress_Pa\n")
        for step in range(0, 101, 10):
            f.write(f"{step},{step * 1e-9},{(step if step <= 80 else 160 - step) * 1e6}\n")
    rmean, radius = 0.5e-6, vt.RADIUS
    with open(os.path.join(run_dir, "critical_elements.csv"), "w") as f:
        f.write("step,time_s,element,x_m,y_m,z_m\n")
        # (step, distance from the axis): skin when above radius - 0.75 um.
        for k, (step, rho) in enumerate([(35, radius - 0.5e-6), (40, 2e-6), (60, radius - 0.7e-6),
                                         (70, 5e-6), (80, radius - 0.8e-6), (90, radius - 0.1e-6),
                                         (95, radius - 0.2e-6)]):
            a = 0.3 * k
            f.write(f"{step},{step * 1e-9},{k},{1e-5},{rho * math.cos(a)},{rho * math.sin(a)}\n")
    first, count, skin = vt.damage_onset(gr.Run(run_dir, False))
    check(abs(first - 35e6) < 1e-3 and count == 5 and abs(skin - 0.4) < 1e-12,
          f"damage_onset: ({first}, {count}, {skin}), expected (35 MPa, 5, 0.4)")
    os.remove(os.path.join(run_dir, "critical_elements.csv"))
    first, count, skin = vt.damage_onset(gr.Run(run_dir, False))
    check(math.isnan(first) and count == 0 and math.isnan(skin),
          f"damage_onset without critical elements: ({first}, {count}, {skin})")
finally:
    shutil.rmtree(run_dir)

finish()
