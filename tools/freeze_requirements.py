"""Write requirements.txt from what pip installed in the current venv.

Only distributions installed by pip are listed: the ROS wheels carry inner ``*.egg-info``
metadata (``rclpy==7.1.5`` …) that is not installable from PyPI, so ``pip freeze`` output
cannot be used as it is.
"""

import importlib.metadata as md
from pathlib import Path

HEADER = """# Leafwind: the one pinned requirements set (installed by ./leafwind setup into .venv).
# ROS 2 Jazzy comes from PyPI wheels (ros-jazzy-*); the ros-* lines are their dependencies.
# Regenerate with `python tools/freeze_requirements.py` after changing a top-level pin.
"""

pins = set()
for dist in md.distributions():
    if (dist.read_text("INSTALLER") or "").strip() == "pip" and dist.metadata["Name"] != "pip":
        pins.add(f"{dist.metadata['Name'].lower()}=={dist.version}")
Path(__file__).resolve().parent.parent.joinpath("requirements.txt").write_text(
    HEADER + "\n".join(sorted(pins)) + "\n"
)
