import pytest
import torch

from semgest.errors import SemgestError
from semgest.threads import DEFAULT_THREADS, configured_threads, ensure_threads, set_threads


def test_argument_then_environment_then_default(monkeypatch):
    monkeypatch.delenv("SEMGEST_THREADS", raising=False)
    assert configured_threads() == DEFAULT_THREADS == 1
    monkeypatch.setenv("SEMGEST_THREADS", "3")
    assert configured_threads() == 3
    assert configured_threads(2) == 2


@pytest.mark.parametrize("text", ["two", "0", "-1"])
def test_bad_values_are_clear_errors(monkeypatch, text):
    monkeypatch.setenv("SEMGEST_THREADS", text)
    with pytest.raises(SemgestError, match=r"SEMGEST_THREADS|thread count"):
        configured_threads()


def test_set_threads_sets_torch():
    before = torch.get_num_threads()
    try:
        assert set_threads(2) == 2
        assert torch.get_num_threads() == 2
    finally:
        torch.set_num_threads(before)


def test_ensure_threads_keeps_a_count_already_chosen(monkeypatch):
    monkeypatch.setenv("SEMGEST_THREADS", "1")
    before = torch.get_num_threads()
    try:
        set_threads(2)
        assert ensure_threads() == 2 and torch.get_num_threads() == 2
    finally:
        torch.set_num_threads(before)


def test_prefetched_gives_the_items_in_order_and_hands_on_errors():
    import threading

    import pytest

    from semgest.threads import Prefetched

    with Prefetched(iter(range(50)), depth=2) as items:
        assert list(items) == list(range(50))

    def failing():
        yield 1
        raise ValueError("bad item")

    with Prefetched(failing()) as items, pytest.raises(ValueError, match="bad item"):
        list(items)
    made = []

    def endless():
        while True:
            made.append(threading.get_ident())
            yield len(made)

    with Prefetched(endless()) as items:
        assert next(iter(items)) == 1
    count = len(made)
    threading.Event().wait(0.3)
    assert len(made) <= count + 1  # the producer stopped with the reader
    assert threading.get_ident() not in made
