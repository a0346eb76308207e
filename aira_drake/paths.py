"""Where the repository's own files are: scenes, the reflections cache, results.

The package is installed in editable mode (`make` does it), so the checkout's root is
the folder above this package.
"""

from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
SCENES_DIR = REPO_ROOT / "scenes"
# The `make demo` landing, which the benchmarks time too.
DEMO_SCENARIO_FILE = SCENES_DIR / "scenarios" / "default_landing.yaml"
REFLECTIONS_CACHE_DIR = REPO_ROOT / ".cache" / "reflections"  # ignored by git
