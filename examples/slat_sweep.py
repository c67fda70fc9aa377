#!/usr/bin/env python3
"""Hemispherical T and R of the grey blinds against their slat angle (issue 21).

Makes the blinds at five slat angles with the built-in genblinds (Radiance's
command line: mat name depth width height N angle), traces each with
fastbsdf.generate (Klems, light from the room and from outside), and plots the
hemispherical transmittance and reflectance of both sides against the angle:

    PYTHONPATH=build/python /usr/bin/python3 examples/slat_sweep.py [out.png]

The slats: 25 mm deep, 20 mm apart over 0.4 m, grey Lambertian (rd 0.7). At 0
degrees they are open (horizontal), at 75 nearly closed: T falls (0.52 to 0.10)
and R rises (0.20 to 0.57) as they close. The two sides' curves lie on each
other: hemispherical T is the same from both sides by reciprocity, and these
two-sided grey slats reflect alike from both.
"""
import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import fastbsdf  # noqa: E402

ANGLES = [0, 20, 40, 60, 75]
SAMPLES = 400


def blinds(path, angle):
    # genblinds runs the slats along y, stacks them along z and gives them depth
    # along x; -rx 90 -ry 90 maps (x, y, z) to (y, -z, -x): slats along x,
    # stacked down y, their depth toward -z from the room side at z = 0.
    path.write_text(
        "void plastic grey 0 0 5 .7 .7 .7 0 0\n"
        f"!genblinds grey slat 0.025 0.4 0.4 20 {angle} | xform -rx 90 -ry 90\n"
    )


def main(out):
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for a in ANGLES:
            scene = Path(tmp) / f"blinds_{a}.rad"
            blinds(scene, a)
            doc = fastbsdf.generate(str(scene), samples=SAMPLES, forward=True, backward=True, seed=1)
            b = fastbsdf.load(doc)
            rows.append((a, b.hh("Transmission Back"), b.hh("Reflection Back"), b.hh("Transmission Front"),
                         b.hh("Reflection Front")))
            print(f"slat angle {a:3d}: T back {rows[-1][1]:.4f}  R back {rows[-1][2]:.4f}  "
                  f"T front {rows[-1][3]:.4f}  R front {rows[-1][4]:.4f}")
    fig, ax = plt.subplots(figsize=(6, 4), dpi=120)
    x = [r[0] for r in rows]
    ax.plot(x, [r[1] for r in rows], "o-", label="T, light from the room")
    ax.plot(x, [r[3] for r in rows], "s--", label="T, light from outside")
    ax.plot(x, [r[2] for r in rows], "o-", label="R, room side")
    ax.plot(x, [r[4] for r in rows], "s--", label="R, outside")
    ax.set_xlabel("slat angle (degrees from horizontal)")
    ax.set_ylabel("hemispherical value")
    ax.set_title("Grey blinds (rd 0.7): hemispherical T and R")
    ax.set_ylim(0, 1)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out)
    print(f"wrote {out}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "slat_sweep.png")
