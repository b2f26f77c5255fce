"""morphwalk.progress: when a bar is drawn, what it shows, and the job-size line."""

from __future__ import annotations

import io

from morphwalk import progress
from morphwalk.progress import Progress, format_bytes, format_duration, print_job_size, progress_enabled


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_enabled_on_a_tty_forced_by_flag_or_environment_and_never_when_quiet(monkeypatch):
    monkeypatch.delenv(progress.PROGRESS_ENV, raising=False)
    assert progress_enabled(stream=_Tty()) is True
    assert progress_enabled(stream=io.StringIO()) is False
    assert progress_enabled(force=True, stream=io.StringIO()) is True
    assert progress_enabled(quiet=True, force=True, stream=_Tty()) is False
    monkeypatch.setenv(progress.PROGRESS_ENV, "1")
    assert progress_enabled(stream=io.StringIO()) is True
    monkeypatch.setenv(progress.PROGRESS_ENV, "0")
    assert progress_enabled(stream=io.StringIO()) is False


def test_a_bar_over_chunks_counts_whole_chunks_with_an_eta():
    stream = io.StringIO()
    with Progress(5, desc="push map", unit="chunks", delay_s=0.0, stream=stream) as bar:
        for _ in range(5):
            bar.update()
    text = stream.getvalue()
    assert "push map" in text and "5/5 chunks" in text and "100%" in text and "<" in text
    assert bar.fraction == 1.0


def test_nothing_is_drawn_before_the_delay_or_when_disabled():
    stream = io.StringIO()
    with Progress(10.0, desc="run", unit="s sim", delay_s=3600.0, stream=stream) as bar:
        bar.set_fraction(0.3)
        bar(0.6)
    assert stream.getvalue() == "" and bar.done == 6.0
    with Progress(10.0, enabled=False, delay_s=0.0, stream=stream) as off:
        off.update(20.0)                                    # clipped to the total
        off.write("not shown")
    assert stream.getvalue() == "" and off.fraction == 1.0


def test_sizes_and_durations_read_well():
    assert format_bytes(299) == "299 B" and format_bytes(59.2e6) == "59.2 MB" and format_bytes(1.5e12) == "1.5 TB"
    assert format_duration(52.2) == "52.2 s" and format_duration(210) == "3.5 min"
    assert format_duration(39_000) == "10.8 h" and format_duration(2.2e5) == "2.5 days"
    stream = io.StringIO()
    print_job_size("push map: 10,000 robots", stream=stream)
    print_job_size("hidden", enabled=False, stream=stream)
    assert stream.getvalue() == "push map: 10,000 robots\n"
