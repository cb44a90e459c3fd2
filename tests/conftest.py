"""Shared test setup: Qt renders offscreen so the suite runs on machines without a display."""

import os

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

from hypothesis import settings  # noqa: E402

# Property tests draw the same examples on every run (seeded randomness): a failure found once is found
# again, and CI cannot turn red by the luck of the draw. Run `pytest --hypothesis-profile=explore` to search
# with fresh random examples.
settings.register_profile("ci", derandomize=True, print_blob=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("SLAMDESK_HYPOTHESIS_PROFILE", "ci"))
