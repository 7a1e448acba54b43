"""Measure the weather and night figures of the README on real renders of ``render.py``.

Renders the default island (seed 1) at 160x90 with the command line's defaults (engine
auto, 16 samples) dry and with the default rain at golden hour, and at night, then prints:
the share of pixels the rain changes (a channel by more than 0.04), the saturation of the
top sky rows, the mean luminance of the lower half (land and sea), and the night's mean
luminance against golden hour's. Usage::

    .venv/bin/python scripts/weather_figures.py [--keep DIR]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LUMA = np.array([0.2126, 0.7152, 0.0722])


def _render(out: str, *flags: str) -> np.ndarray:
    cmd = [sys.executable, os.path.join(ROOT, "scripts", "render.py"), "--resolution", "160x90"]
    cmd += ["--overwrite", "--render-output", out, *flags]
    subprocess.run(cmd, check=True, capture_output=True)
    import bpy

    img = bpy.data.images.load(out)
    w, h = img.size
    px = np.empty(w * h * 4, np.float32)
    img.pixels.foreach_get(px)
    bpy.data.images.remove(img)
    return px.reshape(h, w, 4)[::-1, :, :3]


def _saturation(rgb: np.ndarray) -> float:
    hi, lo = rgb.max(axis=-1), rgb.min(axis=-1)
    return float(((hi - lo) / np.maximum(hi, 1e-4)).mean())


def main() -> int:
    """Render and print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--keep", help="folder for the renders (default: a temporary one)")
    args = ap.parse_args()
    folder = args.keep or tempfile.mkdtemp(prefix="ci_weather_")
    os.makedirs(folder, exist_ok=True)
    dry = _render(os.path.join(folder, "dry.png"))
    wet = _render(os.path.join(folder, "rain.png"), "--rain")
    night = _render(os.path.join(folder, "night.png"), "--time-of-day", "23.5")
    h = dry.shape[0]
    changed = (np.abs(wet - dry).max(axis=-1) > 0.04).mean()
    top, low = slice(0, int(0.15 * h)), slice(h // 2, h)
    print(f"rain changes {100 * changed:.1f} % of the pixels (a channel by > 0.04)")
    print(
        f"sky saturation (top 15 % rows): dry {_saturation(dry[top]):.2f}, "
        f"rain {_saturation(wet[top]):.2f}"
    )
    print(
        f"lower half mean luminance: dry {(dry[low] @ LUMA).mean():.3f}, "
        f"rain {(wet[low] @ LUMA).mean():.3f}"
    )
    print(
        f"mean luminance: golden hour {(dry @ LUMA).mean():.3f}, night {(night @ LUMA).mean():.3f}"
    )
    print(f"renders in {folder}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
