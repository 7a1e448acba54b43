"""Render the README's gallery (and the tutorial's pictures) by their own commands.

    .venv/bin/python scripts/gallery.py            # every picture
    .venv/bin/python scripts/gallery.py noon alpine  # the pictures whose names contain these

Each picture is one run of ``scripts/render.py`` with the flags listed here, the same flags
the README shows beside it (960x540, 16 samples, seed 1 unless a flag says otherwise).
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RENDER = os.path.join(ROOT, "scripts", "render.py")

PICTURES: dict[str, list[str]] = {
    "docs/gallery/golden_hour.jpg": [],
    "docs/gallery/noon.jpg": ["--time-of-day", "12"],
    "docs/gallery/blue_hour.jpg": ["--time-of-day", "19.6"],
    "docs/gallery/night.jpg": ["--time-of-day", "23.5"],
    "docs/gallery/long_lens.jpg": ["--camera-lens", "200", "--camera-target", "peak"],
    "docs/gallery/coast_closeup.jpg": [
        "--camera",
        "coast",
        "--render-frame",
        "60",
        "--camera-lens",
        "60",
        "--no-sky-animate",
        "--time-of-day",
        "15.5",
    ],  # fmt: skip
    "docs/gallery/preset_default.jpg": ["--time-of-day", "16.5"],
    "docs/gallery/preset_archipelago.jpg": ["--preset", "archipelago", "--time-of-day", "16.5"],
    "docs/gallery/preset_volcanic.jpg": ["--preset", "volcanic", "--time-of-day", "16.5"],
    "docs/gallery/preset_atoll.jpg": ["--preset", "atoll", "--time-of-day", "16.5"],
    "docs/gallery/preset_alpine.jpg": ["--preset", "alpine", "--time-of-day", "16.5"],
    "docs/gallery/shading_phong.jpg": ["--shading", "phong", "--time-of-day", "16.5"],
    "docs/gallery/shading_gouraud.jpg": ["--shading", "gouraud", "--time-of-day", "16.5"],
    "docs/gallery/real_dem.jpg": [
        "--heightmap-file",
        "/tmp/jacksboro.tif",
        "--heightmap-sea-level",
        "560",
    ],  # fmt: skip
}
"""Output (relative to the repository) → its flags for scripts/render.py."""


def main(argv: list[str]) -> int:
    """Render the chosen pictures one after another; exit 1 when one fails."""
    failed = 0
    for out, flags in PICTURES.items():
        if argv and not any(word in out for word in argv):
            continue
        if "/tmp/jacksboro.tif" in flags and not os.path.exists("/tmp/jacksboro.tif"):
            subprocess.run(
                [
                    sys.executable,
                    os.path.join(ROOT, "scripts", "dem_example.py"),
                    "/tmp/jacksboro.tif",
                ],
                check=True,
            )
        t0 = time.perf_counter()
        cmd = [sys.executable, RENDER, *flags, "--render-output", out, "--overwrite"]
        result = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        status = "ok" if result.returncode == 0 else f"FAILED ({result.returncode})"
        print(f"gallery: {out} {status} in {time.perf_counter() - t0:.0f} s")
        if result.returncode:
            failed = 1
            print(result.stderr[-2000:], file=sys.stderr)
    return failed


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
