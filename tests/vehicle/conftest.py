"""Suite guards for this room."""

from signalguard import sigint_given_back  # noqa: F401
