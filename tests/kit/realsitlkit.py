"""What the real SITLs say about themselves, not about the flight: kept in one place for the tests
that must tell the judge breaking down from the tool doing wrong."""

from __future__ import annotations

import re

#: PX4 SIH's simulated sensors missing their deadlines on a loaded host: seen in CI runs in flight
#: (it then failsafed and landed at item 0) and after "Disarmed by landing", at nice -10 too.
SIH_STARVED = re.compile(r"MAG #\d+ failed: |Preflight Fail: No valid data from ")
