"""Write the add-on's shipped preset scripts from ``core/presets.py``.

Run after changing a preset or a terrain parameter::

    .venv/bin/python scripts/write_presets.py
"""

from __future__ import annotations

import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

from chance_island_addon.core import presets  # noqa: E402

TARGET = os.path.join(ROOT, "chance_island_addon", "presets", "terrain")


def main() -> int:
    """Rewrite every shipped preset file and remove ones no longer defined."""
    os.makedirs(TARGET, exist_ok=True)
    wanted = {f"{name}.py" for name in presets.preset_names()}
    for name in os.listdir(TARGET):
        if name.endswith(".py") and name not in wanted:
            os.remove(os.path.join(TARGET, name))
    for name in presets.preset_names():
        with open(os.path.join(TARGET, f"{name}.py"), "w", encoding="utf-8") as fh:
            fh.write(presets.preset_script(name))
    print(f"wrote {len(wanted)} presets to {TARGET}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
