"""The frozen entry point: the same `app.cli:main` the `slamdesk` console script runs."""

import sys

from app.cli import main

if __name__ == "__main__":
    sys.exit(main())
