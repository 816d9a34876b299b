"""The elastic field of the impact sphere from scikit-fem, against the DEM's
virial maps (docs/stress-field.md). Run through scripts/fe-sphere, which
installs the packages.

For each snapshot of a run folder written by `shatter impact --stress-at`
(stress/snapshots.csv: time, plate force F, contact radius a from the second
moment of the plate forces), it solves the
axisymmetric, linear elastic, static problem of the undeformed sphere of the
run's diameter: the Hertz pressure p(r) = p0 sqrt(1 - r^2/a^2), p0 = 3F/(2 pi
a^2), acts upwards on the surface below r < a, and the sphere's deceleration
F/M enters as the uniform body force -F/V (d'Alembert), which balances it; u_r
= 0 on the axis and u_z = 0 at the top pole fix the rigid motion. The
quadrature points' stresses, moved to the deformed positions with the bottom
pole at z = 0, are averaged over the DEM's (r, z) cells (weights 2 pi r dA, as
the DEM's are volumes). It writes stress/fe_t<T>us.csv (the DEM map's
columns), stress/compare.csv (ranges and profile differences per time and
component), and the pictures stress/compare_t<T>us.png (maps side by side)
and stress/profiles_t<T>us.png (along the axis and along the lowest row).

Tension is positive, as in the DEM maps; the pressure is -tr(sigma)/3.
"""

import argparse
import csv
import math
import pathlib
import sys

import numpy as np
from skfem import (Basis, BilinearForm, ElementTriP2, ElementVector, FacetBasis, Functional, LinearForm, MeshTri,
                   asm, condense, solve)

COMPONENTS = ["sigma_rr_pa", "sigma_tt_pa", "sigma_zz_pa", "max_shear_pa", "pressure_pa"]
TITLES = ["radial", "hoop", "vertical", "largest shear", "pressure"]


def half_disc(radius, refine):
    """The meridional half-disc r >= 0 of a sphere of `radius` [m], bottom
    pole at z = 0: the elements of skfem's disc mesh on the r > 0 side
    (its edges run along the axis)."""
    m = MeshTri.init_circle(refine)
    centroid = m.p[:, m.t].mean(axis=1)
    t = m.t[:, centroid[0] > 0]
    used = np.unique(t)
    index = -np.ones(m.p.shape[1], dtype=np.int64)
    index[used] = np.arange(used.size)
    p = m.p[:, used] * radius
    p[0] = np.maximum(p[0], 0.0)
    p[1] += radius
    return MeshTri(p, index[t])


def solve_hertz(radius, force, a, youngs, poisson, refine):
    """The static field under the Hertz pressure of `force` [N] over contact
    radius `a` [m]: the basis, the displacement and the force the discrete
    traction carries [N]."""
    mesh = half_disc(radius, refine)
    e = ElementVector(ElementTriP2())
    basis = Basis(mesh, e, intorder=4)
    lam = youngs * poisson / ((1 + poisson) * (1 - 2 * poisson))
    mu = youngs / (2 * (1 + poisson))

    def strains(u, r):
        return u.grad[0][0], u.value[0] / r, u.grad[1][1], u.grad[0][1] + u.grad[1][0]

    @BilinearForm
    def stiffness(u, v, w):
        r = w.x[0]
        err, ett, ezz, grz = strains(u, r)
        vrr, vtt, vzz, vrz = strains(v, r)
        tr = err + ett + ezz
        return 2 * np.pi * r * ((lam * tr + 2 * mu * err) * vrr + (lam * tr + 2 * mu * ett) * vtt
                                + (lam * tr + 2 * mu * ezz) * vzz + mu * grz * vrz)

    p0 = 3 * force / (2 * np.pi * a * a)
    bottom = mesh.facets_satisfying(lambda x: (x[1] < radius) & (x[0] < 1.05 * a), boundaries_only=True)
    fb = FacetBasis(mesh, e, facets=bottom, intorder=6)

    def pressure(w):
        r = w.x[0]
        return p0 * np.sqrt(np.clip(1 - (r / a) ** 2, 0, None)) * np.abs(w.n[1])

    @LinearForm
    def traction(v, w):
        return 2 * np.pi * w.x[0] * pressure(w) * v.value[1]

    carried = Functional(lambda w: 2 * np.pi * w.x[0] * pressure(w)).assemble(fb)
    volume = Functional(lambda w: 2 * np.pi * w.x[0]).assemble(basis)

    @LinearForm
    def inertia(v, w):
        return -2 * np.pi * w.x[0] * (carried / volume) * v.value[1]

    K = asm(stiffness, basis)
    f = asm(traction, fb) + asm(inertia, basis)
    axis_nodes = np.nonzero(mesh.p[0] < 1e-12 * radius)[0]
    axis_facets = mesh.facets_satisfying(lambda x: x[0] < 1e-12 * radius, boundaries_only=True)
    top = int(np.argmax(mesh.p[1] - 1e3 * mesh.p[0]))
    fixed = np.concatenate([basis.nodal_dofs[0, axis_nodes], basis.facet_dofs[0, axis_facets],
                            [basis.nodal_dofs[1, top]]])
    u = solve(*condense(K, f, D=np.unique(fixed)))
    return basis, u, carried, lam, mu


def quadrature_stresses(basis, u, lam, mu):
    """Deformed positions (bottom pole at z = 0) [m], weights 2 pi r dA
    [m^3] and the stresses (rr, tt, zz, rz) [Pa] at the quadrature points."""
    field = basis.interpolate(u)
    x = basis.global_coordinates().value
    r = x[0]
    err, ett, ezz = field.grad[0][0], field.value[0] / r, field.grad[1][1]
    grz = field.grad[0][1] + field.grad[1][0]
    tr = err + ett + ezz
    s = (lam * tr + 2 * mu * err, lam * tr + 2 * mu * ett, lam * tr + 2 * mu * ezz, mu * grz)
    pole = int(np.argmin(basis.mesh.p[1] + 1e3 * basis.mesh.p[0]))
    uz_pole = u[basis.nodal_dofs[1, pole]]
    rd = r + field.value[0]
    zd = x[1] + field.value[1] - uz_pole
    weight = 2 * np.pi * r * basis.dx
    return rd.ravel(), zd.ravel(), weight.ravel(), [c.ravel() for c in s]


def invariants(rr, tt, zz, rz):
    """Pressure, largest shear, s1, s3 of the axisymmetric tensor [Pa]."""
    mean = 0.5 * (rr + zz)
    half = np.sqrt((0.5 * (rr - zz)) ** 2 + rz ** 2)
    a, b = mean + half, mean - half
    s1 = np.maximum(np.maximum(a, b), tt)
    s3 = np.minimum(np.minimum(a, b), tt)
    return -(rr + tt + zz) / 3, 0.5 * (s1 - s3), s1, s3


def bin_cells(r, z, w, s, cell):
    """Weighted means over the (r, z) cells of edge `cell` [m]: rows as the
    DEM map's CSV."""
    ir, iz = np.floor(r / cell).astype(int), np.floor(z / cell).astype(int)
    ok = (ir >= 0) & (iz >= 0)
    rows = {}
    for k in np.nonzero(ok)[0]:
        key = (ir[k], iz[k])
        acc = rows.setdefault(key, [0.0, 0, 0.0, 0.0, 0.0, 0.0])
        acc[0] += w[k]
        acc[1] += 1
        for c in range(4):
            acc[2 + c] += w[k] * s[c][k]
    out = []
    for (i, j), acc in sorted(rows.items(), key=lambda kv: (kv[0][1], kv[0][0])):
        rr, tt, zz, rz = (acc[2 + c] / acc[0] for c in range(4))
        p, q, s1, s3 = invariants(rr, tt, zz, rz)
        out.append({"r_m": (i + 0.5) * cell, "z_m": (j + 0.5) * cell, "count": acc[1], "sigma_rr_pa": rr,
                    "sigma_tt_pa": tt, "sigma_zz_pa": zz, "sigma_rz_pa": rz, "pressure_pa": p, "max_shear_pa": q,
                    "s1_pa": s1, "s3_pa": s3})
    return out


def read_csv(path):
    with open(path) as f:
        return [{k: (float(v) if k != "label" else v) for k, v in row.items()} for row in csv.DictReader(f)]


def write_csv(path, rows):
    keys = list(rows[0].keys())
    with open(path, "w", newline="") as f:
        wr = csv.DictWriter(f, keys)
        wr.writeheader()
        for row in rows:
            wr.writerow({k: (f"{v:.6e}" if isinstance(v, float) else v) for k, v in row.items()})


def grid_of(rows, key, cell):
    nr = int(max(r["r_m"] for r in rows) / cell) + 1
    nz = int(max(r["z_m"] for r in rows) / cell) + 1
    g = np.full((nz, nr), np.nan)
    for row in rows:
        g[int(row["z_m"] / cell), int(row["r_m"] / cell)] = row[key]
    return g


def pictures(stress_dir, label, time_us, dem, fe, cell, extent_mm):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 5, figsize=(17, 9), constrained_layout=True)
    for k, (key, title) in enumerate(zip(COMPONENTS, TITLES)):
        d, f = grid_of(dem, key, cell) * 1e-6, grid_of(fe, key, cell) * 1e-6
        both = np.concatenate([d[np.isfinite(d)], f[np.isfinite(f)]])
        lim = np.percentile(np.abs(both), 99) if both.size else 1.0
        signed = key != "max_shear_pa"
        cmap, vmin = ("RdBu_r", -lim) if signed else ("viridis", 0.0)
        for row, (g, who) in enumerate([(d, "DEM virial"), (f, "FE elastic")]):
            ax = axes[row, k]
            ax.set_facecolor("0.85")
            im = ax.imshow(g, origin="lower", cmap=cmap, vmin=vmin, vmax=lim, aspect="equal",
                           extent=(0, g.shape[1] * cell * 1e3, 0, g.shape[0] * cell * 1e3))
            ax.set_title(f"{who}: {title}")
            ax.set_xlabel("r [mm]")
            ax.set_ylabel("z [mm]")
            ax.set_xlim(0, extent_mm[0])
            ax.set_ylim(0, extent_mm[1])
            fig.colorbar(im, ax=ax, label="MPa", shrink=0.8)
    fig.suptitle(f"t = {time_us:.1f} us: DEM virial stress against the static elastic FE solution (tension positive)")
    fig.savefig(stress_dir / f"compare_t{label}us.png", dpi=80)
    plt.close(fig)

    fig, axes = plt.subplots(1, 2, figsize=(14, 5.5), constrained_layout=True)
    for ax, (name, pick, coord, xlabel) in zip(axes, [
            ("along the axis (r < one cell)", lambda row: row["r_m"] < cell, "z_m", "z [mm]"),
            ("along the lowest row (z < one cell)", lambda row: row["z_m"] < cell, "r_m", "r [mm]")]):
        for k, (key, title) in enumerate(zip(COMPONENTS, TITLES)):
            colour = f"C{k}"
            d = sorted((row[coord] * 1e3, row[key] * 1e-6) for row in dem if pick(row))
            f = sorted((row[coord] * 1e3, row[key] * 1e-6) for row in fe if pick(row))
            if f:
                ax.plot(*zip(*f), "-", color=colour, label=f"FE {title}")
            if d:
                ax.plot(*zip(*d), "o", color=colour, ms=4, label=f"DEM {title}")
        ax.axhline(0, color="grey", lw=0.5)
        ax.set_title(f"t = {time_us:.1f} us, {name}")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("stress [MPa]")
        ax.legend(fontsize=8, ncol=2)
    fig.savefig(stress_dir / f"profiles_t{label}us.png", dpi=80)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=pathlib.Path, help="run folder of `shatter impact --stress-at`")
    ap.add_argument("--youngs", type=float, default=7.42e9, help="macroscopic E [Pa] (docs/calibration.md)")
    ap.add_argument("--poisson", type=float, default=0.183, help="macroscopic nu (docs/calibration.md)")
    ap.add_argument("--refine", type=int, default=6, help="refinements of the disc mesh")
    ap.add_argument("--no-pictures", action="store_true")
    args = ap.parse_args()
    stress_dir = args.run / "stress"
    snaps_path = stress_dir / "snapshots.csv"
    if not snaps_path.exists():
        sys.exit(f"{snaps_path}: missing (run `shatter impact --stress-at ...` first)")
    summary = []
    for snap in read_csv(snaps_path):
        label, force = snap["label"], snap["plate_force_n"]
        # The radius of the Hertz pressure with the DEM's spread of the plate
        # forces (their second moment), else the outermost touching particle.
        a = snap.get("contact_radius_moment_m", snap["contact_radius_m"])
        diameter, cell = snap["specimen_diameter_m"], snap["cell_m"]
        if force <= 0 or a <= 0:
            print(f"t = {snap['time_s'] * 1e6:.1f} us: no plate contact, skipped")
            continue
        basis, u, carried, lam, mu = solve_hertz(0.5 * diameter, force, a, args.youngs, args.poisson, args.refine)
        r, z, w, s = quadrature_stresses(basis, u, lam, mu)
        fe = bin_cells(r, z, w, s, cell)
        write_csv(stress_dir / f"fe_t{label}us.csv", fe)
        dem = read_csv(stress_dir / f"stress_t{label}us.csv")
        p, q, s1, s3 = invariants(*s)
        raw = {"sigma_rr_pa": s[0], "sigma_tt_pa": s[1], "sigma_zz_pa": s[2], "max_shear_pa": q, "pressure_pa": p}
        e_star = 1 / ((1 - args.poisson ** 2) / args.youngs + (1 - 0.25 ** 2) / 7.0e10)
        a_hertz = (3 * force * 0.5 * diameter / (4 * e_star)) ** (1 / 3)
        for key in COMPONENTS:
            dv = np.array([row[key] for row in dem])
            fv = np.array([row[key] for row in fe])
            fe_map = {(round(row["r_m"] / cell), round(row["z_m"] / cell)): row[key] for row in fe}
            axis_pairs = [(row[key], fe_map.get((round(row["r_m"] / cell), round(row["z_m"] / cell))))
                          for row in dem if row["r_m"] < cell]
            axis_pairs = [(d, f) for d, f in axis_pairs if f is not None]
            rms = math.sqrt(sum((d - f) ** 2 for d, f in axis_pairs) / len(axis_pairs)) if axis_pairs else float("nan")
            summary.append({"label": label, "time_s": snap["time_s"], "plate_force_n": force,
                            "contact_radius_m": a, "outer_contact_radius_m": snap["contact_radius_m"],
                            "hertz_contact_radius_m": a_hertz, "fe_force_n": carried,
                            "component": key, "dem_min_pa": float(dv.min()), "dem_max_pa": float(dv.max()),
                            "fe_cells_min_pa": float(fv.min()), "fe_cells_max_pa": float(fv.max()),
                            "fe_points_min_pa": float(raw[key].min()), "fe_points_max_pa": float(raw[key].max()),
                            "axis_rms_difference_pa": rms})
        print(f"t = {snap['time_s'] * 1e6:.1f} us: F = {force:.4g} N, a = {a * 1e3:.3f} mm (Hertz {a_hertz * 1e3:.3f} mm), "
              f"FE largest shear {q.max() * 1e-6:.0f} MPa, hoop {s[1].min() * 1e-6:.0f}..{s[1].max() * 1e-6:.0f} MPa")
        if not args.no_pictures:
            extent = (0.55 * diameter * 1e3, 1.05 * diameter * 1e3)
            pictures(stress_dir, label, snap["time_s"] * 1e6, dem, fe, cell, extent)
    if summary:
        write_csv(stress_dir / "compare.csv", summary)


if __name__ == "__main__":
    main()
