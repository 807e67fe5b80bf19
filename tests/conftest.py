"""pytest configuration: Hypothesis profiles.

The default profile is derandomized, so the suite (and CI) draws the same examples on
every run; ``HYPOTHESIS_PROFILE=explore`` draws fresh random examples (more of them) to
hunt for new counterexamples.
"""

from __future__ import annotations

import os

from hypothesis import settings

settings.register_profile("default", derandomize=True)
settings.register_profile("explore", derandomize=False, max_examples=500)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))
