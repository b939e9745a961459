"""diagnostics.Throttle: a log line on every bad sample goes out at most once a period."""

import cosmos_nodes.diagnostics as diagnostics


def test_throttle_is_due_once_per_period(monkeypatch):
    now = [100.0]
    monkeypatch.setattr(diagnostics.time, 'monotonic', lambda: now[0])
    throttle = diagnostics.Throttle(1.0)
    assert throttle.due()               # the first line always goes out
    assert not throttle.due()
    now[0] = 100.999
    assert not throttle.due()
    now[0] = 101.0
    assert throttle.due()
    now[0] = 101.5
    assert not throttle.due()
