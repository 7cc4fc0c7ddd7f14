"""The real-SITL launchers: clear errors naming the variable, and a clean start and stop by PID."""

from __future__ import annotations

import os

import pytest

from sitl import real

HOME = (2.8167, 101.5012, 12.0)


def test_missing_builds_name_the_variable(monkeypatch, tmp_path):
    monkeypatch.delenv("PX4_SITL_DIR", raising=False)
    monkeypatch.delenv("ARDUPILOT_SITL_BIN", raising=False)
    monkeypatch.delenv("ARDUPILOT_PARM", raising=False)
    with pytest.raises(real.RealSitlError, match=r"^PX4_SITL_DIR is not set"):
        real.start_px4(HOME)
    with pytest.raises(real.RealSitlError, match=r"^ARDUPILOT_SITL_BIN is not set"):
        real.start_ardupilot(HOME)
    monkeypatch.setenv("PX4_SITL_DIR", str(tmp_path))
    with pytest.raises(real.RealSitlError, match=r"PX4_SITL_DIR=.*no executable bin/px4"):
        real.start_px4(HOME)
    fake = tmp_path / "arducopter"
    fake.write_text("#!/bin/sh\n")
    fake.chmod(0o755)
    monkeypatch.setenv("ARDUPILOT_SITL_BIN", str(fake))
    with pytest.raises(real.RealSitlError, match=r"ARDUPILOT_PARM .*copter.parm"):
        real.start_ardupilot(HOME)
    assert real.available("px4") is not None and real.available("ardupilot") is not None


def test_px4_bin_links_every_alias(tmp_path):
    src = tmp_path / "src"
    src.mkdir()
    (src / "px4").write_text("")
    (src / "px4-alias.sh").write_text(
        "#!/bin/sh\nalias commander='px4-commander --instance $px4_instance'\nalias param='x'\n"
    )
    binary = real._px4_bin(src, tmp_path / "bin")
    assert binary.resolve() == (src / "px4").resolve()
    assert (tmp_path / "bin" / "px4-commander").resolve() == (src / "px4").resolve()
    assert (tmp_path / "bin" / "px4-param").is_symlink()


@pytest.mark.parametrize("kind", ["px4", "ardupilot"])
def test_real_sitl_starts_on_its_own_instance_and_stops_by_pid(kind):
    why = real.available(kind)
    if why:
        pytest.skip(why)
    a = real.start(kind, HOME)
    b = real.start(kind, HOME)
    try:
        assert a.instance != b.instance and a.url != b.url
        assert a.workdir != b.workdir and a.workdir.is_dir()
        assert os.getpgid(a.process.pid) == a.process.pid  # its own process group
        if os.geteuid() == 0:  # allowed to run ahead of the tests beside it: it does
            assert os.getpriority(os.PRIO_PROCESS, a.process.pid) == real.SITL_NICE
    finally:
        b.stop()
        a.stop()
    for s in (a, b):
        assert s.process.poll() is not None
        assert not s.workdir.exists()
        with pytest.raises(ProcessLookupError):
            os.killpg(s.process.pid, 0)
