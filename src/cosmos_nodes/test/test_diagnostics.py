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


def test_is_due_takes_nothing(monkeypatch):
    now = [5.0]
    monkeypatch.setattr(diagnostics.time, 'monotonic', lambda: now[0])
    throttle = diagnostics.Throttle(1.0)
    assert throttle.is_due() and throttle.is_due()      # asking twice takes nothing
    assert throttle.due() and not throttle.is_due()
    now[0] = 6.0
    assert throttle.is_due()
