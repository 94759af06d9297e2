"""Stand-in for tests/fuzz, which imports the old name: the fakes live in :mod:`fakes.synth`.
Delete this file once tests/fuzz imports that."""

from fakes.synth import *  # noqa: F403
from fakes.synth import WORDS, FakeRetriever  # noqa: F401
