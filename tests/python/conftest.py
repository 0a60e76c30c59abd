import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
# The package from the tree even when the venv has no editable install.
sys.path.insert(0, str(ROOT / "python"))
os.environ.setdefault("MPLBACKEND", "Agg")
