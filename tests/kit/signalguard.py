"""A suite guard: each test gives back the SIGINT handler it found (the conftests of the rooms
whose tests send or take SIGINT use it)."""

from __future__ import annotations

import signal
from collections.abc import Iterator

import pytest


@pytest.fixture(autouse=True)
def sigint_given_back(request: pytest.FixtureRequest) -> Iterator[None]:
    """A test leaves SIGINT's handler as it found it. asyncio.run installs its own only over the
    default one, so a leaked handler makes a later Ctrl-C test wait forever instead of failing."""
    before = signal.getsignal(signal.SIGINT)
    yield
    after = signal.getsignal(signal.SIGINT)
    if after is not before:
        signal.signal(signal.SIGINT, before)
        pytest.fail(f"{request.node.nodeid} left SIGINT's handler set to {after!r}", pytrace=False)
