"""Stand-in for tests/fuzz, which imports the old name: the fixtures live in
:mod:`fakes.synthesis`. Delete this file once tests/fuzz imports that."""

from fakes.synthesis import *  # noqa: F403
from fakes.synthesis import write_tiny_models  # noqa: F401
