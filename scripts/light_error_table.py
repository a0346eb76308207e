"""Our reflections against the stored Mitsuba 3 references, as a markdown table.

    python scripts/light_error_table.py [tests/data/mitsuba/*.json]

Per case and receiver: the first bounce and the bounce 1-3 sum of our reference gather
and of the fast path, relative to Mitsuba (the table in docs/light.md).
"""

import argparse
from pathlib import Path

from aira_drake.evaluation import mitsuba_references as refs
from aira_drake.paths import REPO_ROOT


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("references", nargs="*", help="stored reference JSON files "
                        "(default: tests/data/mitsuba/*.json)")
    args = parser.parse_args()
    paths = args.references or sorted((REPO_ROOT / "tests" / "data" / "mitsuba").glob("*.json"))
    print(refs.error_table([refs.load_reference(Path(p)) for p in paths]))


if __name__ == "__main__":
    main()
