"""Render six procedural stand-in hands (``lit_meshwm.data.procedural.hand``) to a PNG.

Usage:
    python scripts/render_hand_standin.py --out docs/img/hand_standin.png --seed 0
"""
from __future__ import annotations

import argparse
import logging
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

from lit_meshwm.data.procedural.hand import generate_hands, hand_template  # noqa: E402

log = logging.getLogger(__name__)


def shade(tris: np.ndarray, base: np.ndarray, light: np.ndarray) -> np.ndarray:
    """Lambert + ambient face colours ``(F, 4)`` for triangles ``(F, 3, 3)``."""
    n = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    lam = np.clip(n @ light, 0.0, 1.0)
    rgb = base[None, :3] * (0.35 + 0.65 * lam[:, None])
    return np.column_stack([np.clip(rgb, 0, 1), np.ones(len(tris))])


def draw(ax, verts: np.ndarray, faces: np.ndarray, title: str) -> None:
    """One hand in view coordinates: x right, y (fingers) up, the back of the hand facing the viewer."""
    pts = np.column_stack([verts[:, 0], -verts[:, 2], verts[:, 1]])  # (V, 3)
    tris = pts[faces]  # (F, 3, 3)
    elev, azim = np.deg2rad(22.0), np.deg2rad(-125.0)
    view = np.array([np.cos(elev) * np.cos(azim), np.cos(elev) * np.sin(azim), np.sin(elev)])
    light = view + np.array([-0.3, 0.0, 0.6])
    light /= np.linalg.norm(light)
    colors = shade(tris, np.array([0.93, 0.72, 0.58]), light)
    ax.add_collection3d(Poly3DCollection(tris, facecolors=colors, edgecolors=(0, 0, 0, 0.08), linewidths=0.2))
    center = (pts.max(0) + pts.min(0)) / 2
    half = (pts.max(0) - pts.min(0)).max() / 2
    for set_lim, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), center):
        set_lim(c - half, c + half)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=np.rad2deg(elev), azim=np.rad2deg(azim))
    ax.set_axis_off()
    ax.set_title(title, fontsize=9)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("docs/img/hand_standin.png"))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--dpi", type=int, default=110)
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(message)s")

    faces = hand_template().faces
    frames = generate_hands(6, seed=args.seed)  # (6, 778, 3)
    fig = plt.figure(figsize=(10.5, 7.0))
    for i, verts in enumerate(frames):
        ax = fig.add_subplot(2, 3, i + 1, projection="3d")
        draw(ax, verts, faces, f"seed {args.seed}, hand {i}")
    fig.suptitle("Procedural Hand stand-in: 778 vertices, 1538 faces, 16-edge wrist boundary", fontsize=11)
    fig.subplots_adjust(left=0, right=1, bottom=0, top=0.92, wspace=0, hspace=0.05)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=args.dpi)
    log.info("wrote %s (%.0f KB)", args.out, args.out.stat().st_size / 1024)


if __name__ == "__main__":
    main()
