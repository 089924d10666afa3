"""`python -m emc.hospital 0 1 3`: visit the cabinets in the given order (EMC 2019).

The robot is handed the world file without its `scenario`: the map, never more.
"""
from __future__ import annotations

import sys

from emc import app


def main(argv: list[str] | None = None) -> int:
    parser = app.build_parser("hospital", "Hospital challenge: visit the given cabinets in order.")
    return app.run("hospital", parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
