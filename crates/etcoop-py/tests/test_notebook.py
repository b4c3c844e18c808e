"""Notebook use: to_pandas() indexed by t, the HTML summary with its inline figure, figure(),
and the progress reports of run and sweep (which never change a result)."""
from __future__ import annotations

import base64
import concurrent.futures
import re
import sys
import types

import numpy as np
import pytest

import etcoop
from etcoop import _notebook


@pytest.fixture(scope="module")
def paper():
    return etcoop.run("paper", wall_time=False)


def _same_run(a, b):
    assert a.columns == b.columns
    for c in a.columns:
        assert np.array_equal(a.trace[c], b.trace[c]), c
    assert a.summary == b.summary


# ----------------------------------------------------------------------------- to_pandas


@pytest.mark.parametrize("name", ["paper", "paper-3d-passive"])
def test_to_pandas_is_indexed_by_time_with_every_column(name):
    pd = pytest.importorskip("pandas")
    r = etcoop.run(name)
    df = r.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert df.index.name == "t"
    assert np.array_equal(df.index.to_numpy(), r.trace["t"])
    assert list(df.columns) == [c for c in r.columns if c != "t"]
    assert list(df.reset_index().columns) == r.columns  # trace.csv's columns, in order
    for c in df.columns:
        assert np.array_equal(df[c].to_numpy(), r.trace[c]), c
    assert len(df) == r.summary["samples"]


def test_to_pandas_without_pandas_says_how_to_get_it(paper, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)  # `import pandas` raises ImportError
    with pytest.raises(ImportError, match=r"to_pandas\(\) needs pandas.*pip install pandas"):
        paper.to_pandas()


# ----------------------------------------------------------------------------- HTML, figure


def test_repr_html_has_the_summary_table_and_an_inline_png(paper):
    page = paper._repr_html_()
    m = paper.summary["metrics"]
    for text in ("paper", paper.summary["controller"], paper.summary["communication"]["trigger"],
                 f"{m['transmissions']:,} / {m['transmissions_tt']:,}",
                 f"{100 * m['bandwidth_saving']:.1f} %", "diverged"):
        assert text in page, text
    err = m["max_error_after_window"]
    assert f"{1e3 * err[0]:.3g} mm" in page
    found = re.search(r"src='data:image/png;base64,([A-Za-z0-9+/=]+)'", page)
    assert found, page[:500]
    png = base64.b64decode(found.group(1))
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000
    assert png == paper.figure("png")  # the same drawing, deterministic


def test_repr_html_of_a_diverged_run_says_why():
    r = etcoop.run("paper-gains")
    assert r.diverged
    page = r._repr_html_()
    assert "yes, at t = " in page and "diverged" in page
    assert "data:image/png;base64," in page  # the rows before the divergence are drawn


def test_figure_formats(paper):
    svg = paper.figure("svg").decode("utf-8")
    assert svg.lstrip().startswith("<svg") or svg.lstrip().startswith("<?xml")
    assert "transmissions" in svg and "object path" in svg
    assert paper.figure("PNG")[:4] == b"\x89PNG"
    with pytest.raises(ValueError, match="png.*svg"):
        paper.figure("jpg")


def test_figure_of_a_scenario_without_reference():
    r = etcoop.run("paper-passive")
    assert "epx" not in r.columns
    assert r.figure()[:4] == b"\x89PNG"
    assert "data:image/png;base64," in r._repr_html_()


# ----------------------------------------------------------------------------- progress


class FakeTqdm:
    """A stand-in for tqdm.auto.tqdm that records what a bar is told."""

    bars: list = []

    def __init__(self, total=None, desc=None, unit=None, **kw):
        self.total, self.desc, self.unit, self.n, self.closed = total, desc, unit, 0, False
        FakeTqdm.bars.append(self)

    def update(self, k):
        self.n += k

    def close(self):
        self.closed = True


@pytest.fixture
def fake_tqdm(monkeypatch):
    auto = types.ModuleType("tqdm.auto")
    auto.tqdm = FakeTqdm
    pkg = types.ModuleType("tqdm")
    pkg.auto = auto
    monkeypatch.setitem(sys.modules, "tqdm", pkg)
    monkeypatch.setitem(sys.modules, "tqdm.auto", auto)
    FakeTqdm.bars = []
    return FakeTqdm


def test_run_progress_callback_and_same_bits(paper):
    seen = []
    r = etcoop.run("paper", wall_time=False, progress=lambda d, t: seen.append((d, t)))
    _same_run(r, paper)
    assert seen, "no progress report"
    total = seen[-1][1]
    assert seen[-1] == (total, total) and total == etcoop.Simulation("paper").total_steps
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)


def test_run_progress_with_python_blocks_gives_the_same_bits():
    class Every:
        def decide(self, ctx):
            return bool(ctx.t > 0.5)

    seen = []
    a = etcoop.run("paper-passive", trigger=Every(), wall_time=False, progress=False)
    b = etcoop.run("paper-passive", trigger=Every(), wall_time=False,
                   progress=lambda d, t: seen.append((d, t)))
    _same_run(a, b)
    assert seen[-1][0] == seen[-1][1]


def test_a_progress_callback_that_raises_stops_the_run():
    def boom(done, total):
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        etcoop.run("paper", progress=boom)


def test_progress_false_is_silent_and_none_waits_for_the_delay(fake_tqdm, monkeypatch, paper):
    etcoop.run("paper", progress=False)
    etcoop.sweep("paper", params={"trigger.xi": [0.3, 0.5]}, progress=False)
    assert fake_tqdm.bars == []
    # None: nothing for work shorter than the delay ...
    monkeypatch.setattr(_notebook, "AUTO_DELAY_S", 1e9)
    etcoop.run("paper")
    assert fake_tqdm.bars == []
    # ... a bar once it lasts longer (delay 0 here), finished and closed at the end.
    monkeypatch.setattr(_notebook, "AUTO_DELAY_S", 0.0)
    r = etcoop.run("paper", wall_time=False)
    _same_run(r, paper)
    [bar] = fake_tqdm.bars
    assert bar.n == bar.total == etcoop.Simulation("paper").total_steps
    assert bar.closed and bar.unit == "step"


def test_progress_true_shows_a_bar_for_a_sweep(fake_tqdm):
    records = etcoop.sweep("paper", params={"trigger.xi": [0.3, 0.5]}, seeds=2, progress=True)
    [bar] = fake_tqdm.bars
    assert bar.n == bar.total == len(records) == 4
    assert bar.closed and bar.unit == "run"


def test_progress_without_tqdm_is_silent(monkeypatch):
    monkeypatch.setitem(sys.modules, "tqdm", None)
    monkeypatch.setitem(sys.modules, "tqdm.auto", None)
    monkeypatch.setattr(_notebook, "AUTO_DELAY_S", 0.0)
    assert etcoop.run("paper-passive", progress=True).summary["samples"] > 0
    assert len(etcoop.sweep("paper-passive", seeds=2)) == 2


def test_sweep_progress_local_and_executor_same_records():
    params = {"trigger.xi": [0.3, 0.5, 0.7]}
    plain = etcoop.sweep("paper", params=params, seeds=2, progress=False)
    seen = []
    local = etcoop.sweep("paper", params=params, seeds=2,
                         progress=lambda d, t: seen.append((d, t)))
    assert local == plain
    assert seen[-1] == (6, 6) and all(t == 6 for _, t in seen)
    pooled_seen = []
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        pooled = etcoop.sweep("paper", params=params, seeds=2, client=pool, chunk_size=2,
                              progress=lambda d, t: pooled_seen.append((d, t)))
    assert pooled == plain
    assert pooled_seen == [(0, 6), (2, 6), (4, 6), (6, 6)]


def test_bad_progress_argument():
    with pytest.raises(TypeError, match="progress"):
        etcoop.run("paper-passive", progress="yes")


def test_the_real_tqdm_draws_a_bar(capsys):
    pytest.importorskip("tqdm")
    etcoop.run("paper-passive", progress=True)
    err = capsys.readouterr().err
    assert "etcoop.run" in err and "step" in err, err
