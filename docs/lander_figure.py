"""Draw ``docs/img/lander_model.png``: the lander-contact model on a small terrain.

Run: ``.venv/bin/python docs/lander_figure.py``. The numbers in the figure are what
:func:`landsight.hazard.contact.lander_contact` computes for the drawn lander; the resting plane
drawn is recomputed here from the pads' contact heights as the model states it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def main() -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle

    from landsight.hazard.contact import lander_contact
    from landsight.hazard.contact_geometry import contact_geometry
    from landsight.hazard.lander import load_lander

    s = 0.05
    n = 121
    c = n // 2
    lander = load_lander("hda-reference", yaw_deg=0.0)
    jj, ii = np.meshgrid(np.arange(n), np.arange(n))
    x, y = (jj - c) * s, -(ii - c) * s
    z = 0.04 * x + 0.02 * np.sin(2.5 * y)  # a gentle slope with ripples
    z += 0.25 * np.exp(-((x - 1.45) ** 2 + y ** 2) / 0.02)  # a rock under the east pad
    z += 0.5 * np.clip(1 - ((x + 0.5) ** 2 + y ** 2) / 0.05, 0, None) ** 0.5  # a boulder
    m = lander_contact(z, s, lander)
    geo = contact_geometry(lander, s)
    tilt, prot = m.tilt_deg[c, c], m.protrusion_m[c, c]

    # the resting plane, as the model builds it: pad contacts, then the hull facet(s)
    from scipy import ndimage
    foot = np.zeros((2 * 6 + 1,) * 2, bool)
    foot[geo.pad_disc_di + 6, geo.pad_disc_dj + 6] = True
    padmax = ndimage.maximum_filter(z, footprint=foot)
    px, py = geo.pad_x_m[0], geo.pad_y_m[0]
    ph = np.array([padmax[c + di, c + dj] for di, dj in zip(geo.pad_di[0], geo.pad_dj[0],
                                                            strict=True)])
    planes = []
    for t in range(geo.n_triples[0]):
        tri = geo.triples[0, t]
        a, b, cc = geo.plane_inverse[0, t] @ ph[tri]
        others = [k for k in range(4) if k not in tri]
        if all(ph[k] <= a * px[k] + b * py[k] + cc + 1e-9 for k in others):
            planes.append((a, b, cc))
    worst = max(planes, key=lambda p: np.max(z - (p[0] * x + p[1] * y + p[2])))
    a, b, cc = worst

    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(11, 4.4), layout="constrained",
                                   gridspec_kw={"width_ratios": [1, 1.5]})
    ext = [x.min() - s / 2, x.max() + s / 2, y.min() - s / 2, y.max() + s / 2]
    im = ax0.imshow(z, extent=ext, cmap="gist_earth")
    fig.colorbar(im, ax=ax0, label="terrain height (m)", shrink=0.8)
    ax0.add_patch(Circle((0, 0), lander.plate_radius_m, fill=False, lw=2, color="white"))
    for k in range(4):
        ax0.add_patch(Circle((px[k], py[k]), lander.pad_radius_m, fill=False, lw=2,
                             color="orange"))
        ax0.annotate(f"pad {k}", (px[k], py[k]), color="orange", ha="center", va="center",
                     fontsize=8)
    ax0.set_title("top view: base plate (white), footpads (orange)")
    ax0.set_xlabel("x east (m)")
    ax0.set_ylabel("y north (m)")

    # side view along y = 0: pads 0 and 2, the rock under pad 0 and the boulder
    ax1.plot(x[c], z[c], color="saddlebrown", label="terrain along y = 0")
    xs = np.linspace(-lander.plate_radius_m, lander.plate_radius_m, 50)
    ax1.plot(xs, a * xs + cc, color="tab:blue", lw=2,
             label=f"resting plane (tilt {tilt:.1f} deg)")
    ax1.plot(xs, a * xs + cc + lander.obstacle_limit_m, ":", color="tab:blue",
             label=f"belly: {lander.obstacle_limit_m:g} m clearance above it")
    for k in (0, 2):
        ax1.plot([px[k] - lander.pad_radius_m, px[k] + lander.pad_radius_m], [ph[k], ph[k]],
                 color="orange", lw=5, solid_capstyle="butt")
    ax1.plot([], [], color="orange", lw=5, label="pads at their contact height")
    bi, bj = np.unravel_index(np.argmax(np.where(np.hypot(x, y) <= lander.plate_radius_m,
                                                 z - (a * x + b * y + cc), -np.inf)), z.shape)
    bx, btop = x[bi, bj], z[bi, bj]
    ax1.annotate("", xy=(bx, btop), xytext=(bx, a * bx + b * y[bi, bj] + cc),
                 arrowprops={"arrowstyle": "<->", "color": "crimson", "lw": 2})
    ax1.text(bx + 0.08, btop - 0.1, f"protrusion\n{prot:.2f} m", color="crimson")
    verdict = "safe" if m.safe[c, c] else "UNSAFE"
    ax1.set_title(f"side view (pads 0, 2): {verdict}, {prot:.2f} m above the plane vs "
                  f"{lander.obstacle_limit_m:g} m clearance", fontsize=10)
    ax1.set_xlabel("x east (m)")
    ax1.set_ylabel("height (m)")
    ax1.set_xlim(-lander.plate_radius_m - 0.1, lander.plate_radius_m + 0.1)
    ax1.legend(loc="upper left", fontsize=8)
    out = Path(__file__).resolve().parent / "img" / "lander_model.png"
    fig.savefig(out, dpi=130)
    print(f"{out}: tilt {tilt:.3f} deg, protrusion {prot:.3f} m, safe {bool(m.safe[c, c])}")
    return out


if __name__ == "__main__":
    main()
