"""Where the project's data lives, found relative to the package (never the working directory)."""

from __future__ import annotations

from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
REPO_DIR = PACKAGE_DIR.parent
#: object sets and saved scenes that ship with the product
SCENES_DIR = REPO_DIR / "scenes"
#: shipped checkpoints and their model card
CHECKPOINTS_DIR = REPO_DIR / "checkpoints"
DEFAULT_CHECKPOINT = CHECKPOINTS_DIR / "vgn_ours.pt"
SCHEMAS_DIR = PACKAGE_DIR / "schemas"
ASSETS_DIR = PACKAGE_DIR / "sim" / "assets"
