"""Largest fragment against impact velocity, and F(m), for the paper's
16 mm sphere at 100-140 m/s (docs/python.md).

    python host/python/examples/velocity_study.py

runs 5 velocities x 2 realizations of the paper's sphere (hours on a
laptop: each run is ~40,000 steps of 22,000 particles); it resumes where it
stopped when run again. With SHATTER_EXAMPLE_SMALL=1 it runs a 3 mm sphere
for 20 us at two velocities instead (seconds; the tests run it so).
Outputs go to ./velocity-study/: the sweep's run folders, analysis.json, and
with matplotlib installed largest_fragment.png and mass_distribution.png.
"""

import os

import shatter

small = os.environ.get("SHATTER_EXAMPLE_SMALL") == "1"
out = "velocity-study"

if small:
    settings = dict(diameter=3e-3, realizations=1, stop_rule="max-time", max_time=20e-6)
    velocities_asked = [150.0, 200.0]
else:
    settings = dict(preset="paper", realizations=2)
    velocities_asked = [100.0, 110.0, 120.0, 130.0, 140.0]

report = shatter.sweep(velocities_asked, out=out, seed=1, **settings)
analysis = report["analysis"]

# Largest fragment mass over the specimen mass, mean over realizations.
velocities = [row["velocity_m_s"] for row in analysis["largest_masses"]]
largest = [row["largest_mass_fraction"]["mean"] for row in analysis["largest_masses"]]
spread = [row["largest_mass_fraction"]["std_dev"] or 0.0 for row in analysis["largest_masses"]]
for v, m in zip(velocities, largest):
    print(f"{v:6.1f} m/s: largest fragment {m:.3f} of the mass")

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib is not installed: no plots (pip install matplotlib)")
else:
    fig, ax = plt.subplots()
    ax.errorbar(velocities, largest, yerr=spread, marker="o", capsize=3)
    ax.set_xlabel("impact velocity [m/s]")
    ax.set_ylabel("largest fragment mass / specimen mass")
    fig.savefig(os.path.join(out, "largest_fragment.png"), dpi=120)

    fig, ax = plt.subplots()
    for v in analysis["velocities"]:
        f = v["mass_distribution"]
        points = [(c, d) for c, d in zip(f["bins"]["centres"], f["density"]) if d > 0]
        if points:
            ax.loglog(*zip(*points), marker=".", label=f"{v['velocity_m_s']:g} m/s")
    ax.set_xlabel("fragment mass / specimen mass")
    ax.set_ylabel("F(m)")
    ax.legend()
    fig.savefig(os.path.join(out, "mass_distribution.png"), dpi=120)
    print(f"wrote {out}/largest_fragment.png and {out}/mass_distribution.png")
