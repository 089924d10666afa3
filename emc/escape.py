"""`python -m emc.escape`: leave an unknown room through its corridor (EMC 2019).

The robot starts blind: it is handed nothing of the world file.
"""
from __future__ import annotations

import sys

from emc import app


def main(argv: list[str] | None = None) -> int:
    parser = app.build_parser("escape", "Escape room challenge: leave the room and cross the finish line.")
    return app.run("escape", parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
