"""Draw docs/figures/frames.svg, the frames of a robot file (docs/robots.md): `python docs/figures/frames.py`.

Left, a robot: the base frame B at the base CoM, an arm's mount frame 0, its link frames placed by modified
DH steps, each link's CoM and the tip frame. Right, one DH step from frame i-1 to frame i (Craig): alpha about
x_{i-1}, a along x_{i-1}, theta + offset about z_i, d along z_i. The frames are computed with spacectl's own
transforms (dh_transform, rot_rpy); the SVG has no date and fixed ids, so the same code draws the same bytes.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from spacectl.model.description import dh_transform, rot_rpy
from spacectl.views.report.figures import pyplot, to_svg

OUT = Path(__file__).with_suffix(".svg")
AXES = (("x", "tab:red"), ("y", "tab:green"), ("z", "tab:blue"))


def triad(ax, T: np.ndarray, name: str, size: float, axes: str = "xyz", where=(0.04, 0.04, -0.1)) -> None:
    """A frame: its axes as arrows (x red, y green, z blue) and its name by its origin."""
    o = T[:3, 3]
    for k, (axis, colour) in enumerate(AXES):
        if axis not in axes:
            continue
        e = T[:3, k] * size
        ax.quiver(*o, *e, color=colour, linewidth=1.2, arrow_length_ratio=0.18)
        ax.text(*(o + 1.12 * e), f"{axis}{name}", color=colour, fontsize=7)
    ax.text(*(o + np.array(where)), f"{{{name}}}", fontsize=8, weight="bold")


def line(ax, a, b, **style) -> None:
    ax.plot(*np.array([a, b]).T, **{"color": "0.3", "linewidth": 0.9, **style})


def arc(ax, centre, u, v, angle: float, radius: float, label: str, colour: str, where=(0.0, 0.0, 0.0)) -> None:
    """An arc of ``angle`` rad from unit vector u towards unit vector v (v normal to u), labelled mid-way."""
    phi = np.linspace(0.0, angle, 30)
    points = centre + radius * (np.outer(np.cos(phi), u) + np.outer(np.sin(phi), v))
    ax.plot(*points.T, color=colour, linewidth=1.4)
    mid = centre + 1.1 * radius * (math.cos(angle / 2) * u + math.sin(angle / 2) * v) + np.array(where)
    ax.text(*mid, label, color=colour, fontsize=8)


def setup(ax, points: np.ndarray, elev: float, azim: float, title: str) -> None:
    """Equal axes around ``points``, orthographic, no box."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre, half = (lo + hi) / 2, max(hi - lo) / 2
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1), zoom=1.6)
    ax.set_proj_type("ortho")
    ax.view_init(elev=elev, azim=azim)
    ax.set_axis_off()
    ax.set_title(title, fontsize=9)


def robot_panel(ax) -> None:
    """Base B, an arm's mount frame 0, three DH links with their CoMs, the tip frame."""
    s = 0.5  # half the base's side
    corners = np.array([[x, y, z] for x in (-s, s) for y in (-s, s) for z in (-s, s)])
    for i, j in [(0, 1), (2, 3), (4, 5), (6, 7), (0, 2), (1, 3), (4, 6), (5, 7), (0, 4), (1, 5), (2, 6), (3, 7)]:
        line(ax, corners[i], corners[j], color="0.6", linewidth=0.6)
    ax.text(-s, -s, -s - 0.2, "base: frame B at its CoM", fontsize=7)
    triad(ax, np.eye(4), "B", 0.4, where=(-0.05, 0.0, -0.15))
    mount = np.eye(4)
    mount[:3, :3] = rot_rpy(0.0, math.radians(90.0), 0.0)  # z0 out of the +x face
    mount[:3, 3] = [s, 0.0, 0.25]
    line(ax, np.zeros(3), mount[:3, 3], linestyle="--")
    ax.text(*(mount[:3, 3] / 2 + [0.0, 0.0, -0.12]), "mount", fontsize=7)
    triad(ax, mount, "0", 0.3, where=(0.0, 0.0, -0.15))
    # (alpha_deg, a, d, theta_deg) of each DH step, and the link's com in its own frame
    steps = [(0.0, 0.0, 0.45, 0.0), (-90.0, 0.3, 0.0, -135.0), (0.0, 0.8, 0.0, 40.0)]
    coms = [np.array([0.0, 0.0, -0.15]), np.array([0.4, 0.0, 0.0]), np.array([0.3, 0.0, 0.0])]
    labels = [(0.0, 0.0, 0.08), (0.06, 0.0, -0.1), (0.0, 0.0, 0.08)]  # where each frame's name goes
    com_labels = [(0.0, 0.0, 0.05), (0.05, 0.0, -0.04), (0.0, 0.0, -0.12)]
    T, points = mount, [corners, mount[None, :3, 3]]
    for i, ((alpha, a, d, theta), com) in enumerate(zip(steps, coms, strict=True), start=1):
        T_next = T @ dh_transform(math.radians(alpha), a, d, math.radians(theta))
        line(ax, T[:3, 3], T_next[:3, 3], color="0.2", linewidth=3.0, alpha=0.3)
        T = T_next
        triad(ax, T, str(i), 0.25, axes="xz", where=labels[i - 1])
        c = T[:3, :3] @ com + T[:3, 3]
        ax.scatter(*c, color="black", s=10)
        ax.text(*(c + np.array(com_labels[i - 1])), f"com {i}", fontsize=7)
        points.append(T[None, :3, 3])
    tip = T @ dh_transform(0.0, 0.6, 0.0, 0.0)
    line(ax, T[:3, 3], tip[:3, 3], color="0.2", linewidth=3.0, alpha=0.3)
    triad(ax, tip, "tip", 0.25, where=(0.0, 0.0, -0.15))
    points.append(tip[None, :3, 3])
    setup(ax, np.vstack(points), 20.0, -65.0, "base, mount, links, tip")


def dh_panel(ax) -> None:
    """One modified DH step from frame i-1 to frame i with its four parameters."""
    alpha, a, d, theta = math.radians(50.0), 2.5, 2.0, math.radians(65.0)
    T0 = np.eye(4)
    A = dh_transform(alpha, a, 0.0, 0.0)  # after Rx(alpha) Tx(a): on joint axis i, before theta and d
    Ti = dh_transform(alpha, a, d, theta)
    x0, z0, zi, xi = T0[:3, 0], T0[:3, 2], Ti[:3, 2], Ti[:3, 0]
    line(ax, -0.3 * z0, 1.4 * z0, linestyle=":")
    ax.text(*(1.45 * z0), "joint i-1", fontsize=7)
    p, o = A[:3, 3], Ti[:3, 3]
    line(ax, p - 0.3 * zi, p + (d + 0.9) * zi, linestyle=":")
    ax.text(*(p + (d + 0.95) * zi), "joint i", fontsize=7)
    triad(ax, T0, "i-1", 0.7, where=(-0.1, 0.0, -0.3))
    triad(ax, Ti, "i", 0.7, where=(0.1, 0.0, -0.3))
    line(ax, np.zeros(3), p, color="black", linewidth=1.6)
    ax.text(*(p * 0.55 + [0.0, 0.0, -0.25]), "a", fontsize=9, weight="bold")
    line(ax, p, o, color="black", linewidth=1.6)
    ax.text(*((p + o) / 2 + [0.1, 0.0, 0.0]), "d", fontsize=9, weight="bold")
    line(ax, p, p + 1.2 * z0, linestyle="--", linewidth=0.7)  # z_{i-1} carried to joint i
    arc(ax, p, z0, np.cross(x0, z0), alpha, 1.0, "alpha_deg", "tab:orange", where=(0.3, 0.0, -0.3))
    line(ax, o, o + 1.0 * x0, linestyle="--", linewidth=0.7)  # x_{i-1} carried to frame i
    arc(ax, o, x0, np.cross(zi, x0), theta, 0.8, "theta + offset_deg", "tab:purple", where=(0.1, 0.0, 0.15))
    points = np.array([-0.3 * z0, 1.4 * z0, p + (d + 0.9) * zi, o + 0.7 * xi, p - 0.3 * zi, o + 1.6 * x0])
    setup(ax, points, 20.0, -62.0, "one DH step, frame i-1 to frame i")


def main(out: Path = OUT) -> None:
    plt = pyplot()
    fig = plt.figure(figsize=(9.0, 3.6))
    robot_panel(fig.add_subplot(1, 2, 1, projection="3d"))
    dh_panel(fig.add_subplot(1, 2, 2, projection="3d"))
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.0, top=0.93, wspace=0.02)
    out.write_text(to_svg(fig))


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else OUT)
