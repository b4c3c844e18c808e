"""Notebook conveniences: ``RunResult.to_pandas()``, ``RunResult._repr_html_()`` and the
progress reports of ``etcoop.run`` / ``etcoop.sweep`` (tqdm when installed).

pandas and tqdm are optional and imported only when used.
"""
from __future__ import annotations

import base64
import html
import math
import time
from typing import TYPE_CHECKING, Any, Callable, Dict, List, Optional, Tuple, Union

if TYPE_CHECKING:
    from ._etcoop import RunResult

#: ``progress=`` of ``run`` and ``sweep``: ``None`` (a tqdm bar once the work has lasted
#: ``AUTO_DELAY_S``, when tqdm is installed; nothing otherwise), ``True`` (a bar from the start,
#: when tqdm is installed), ``False`` (nothing) or a callable ``f(done, total)``.
Progress = Union[bool, None, Callable[[int, int], Any]]

#: With ``progress=None``, a bar appears only for work that lasts longer than this, s.
AUTO_DELAY_S = 1.0


def _pandas() -> Any:
    try:
        import pandas
    except ImportError as e:
        raise ImportError(
            "RunResult.to_pandas() needs pandas, which is not installed: "
            "pip install pandas (or pip install 'etcoop[pandas]')"
        ) from e
    return pandas


def to_pandas(result: "RunResult") -> Any:
    """The trace as a DataFrame indexed by ``t``, every other column in trace.csv order."""
    pd = _pandas()
    trace = result.trace
    names = [c for c in result.columns if c != "t"]
    data = {c: trace[c] for c in names}
    if "t" in trace:
        index = pd.Index(trace["t"], name="t")
    else:  # a trace always has t (docs/outputs.md); keep the rows' order otherwise
        index = None
    return pd.DataFrame(data, index=index, columns=names)


# ----------------------------------------------------------------------------- HTML summary


def _num(x: Any, digits: int = 4) -> str:
    if x is None:
        return "–"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return f"{x:,}"
    if isinstance(x, float):
        if not math.isfinite(x):
            return str(x)
        return f"{x:.{digits}g}"
    return str(x)


def summary_rows(summary: Dict[str, Any]) -> List[Tuple[str, str]]:
    """The (label, value) rows of the HTML summary, from a summary.json dict."""
    comm = summary.get("communication") or {}
    metrics = summary.get("metrics") or {}
    rows: List[Tuple[str, str]] = [
        ("scenario", _num(summary.get("scenario"))),
        ("controller (law)", _num(summary.get("controller"))),
        ("trigger", _num(comm.get("trigger"))),
        ("channel", _num(comm.get("channel"))),
        (
            "duration, sample time",
            f"{_num(summary.get('duration_s'))} s, {_num(summary.get('sample_time_s'))} s",
        ),
        ("samples", _num(summary.get("samples"))),
    ]
    n, n_tt = metrics.get("transmissions"), metrics.get("transmissions_tt")
    if n is not None and n_tt:
        rows.append(("transmissions N / N_TT", f"{_num(n)} / {_num(n_tt)}"))
        saving = metrics.get("bandwidth_saving")
        if saving is not None:
            rows.append(("bandwidth saving 1 − N/N_TT", f"{100 * saving:.1f} %"))
    elif comm.get("transmissions") is not None:
        rows.append(("transmissions", _num(comm.get("transmissions"))))
    inter = metrics.get("inter_event") or {}
    if inter.get("min_s") is not None:
        rows.append((
            "inter-event time min / mean / max",
            f"{_num(inter.get('min_s'))} / {_num(inter.get('mean_s'))} / "
            f"{_num(inter.get('max_s'))} s",
        ))
    err = metrics.get("max_error_after_window")
    if err is not None and len(err) == 3:
        rows.append((
            f"max |e| after {_num(metrics.get('window_s'))} s (p_x, p_z, φ)",
            f"{1e3 * err[0]:.3g} mm, {1e3 * err[1]:.3g} mm, {1e3 * err[2]:.3g} mrad",
        ))
    iav = metrics.get("iav_error")
    if iav is not None and len(iav) == 3:
        rows.append((
            "IAV of e (p_x, p_z, φ)",
            f"{1e3 * iav[0]:.3g} mm·s, {1e3 * iav[1]:.3g} mm·s, {1e3 * iav[2]:.3g} mrad·s",
        ))
    fi = metrics.get("internal_force_rms_after_window")
    if fi is not None:
        rows.append(("internal force RMS after the window", f"{_num(fi)} N"))
    if summary.get("diverged"):
        rows.append((
            "diverged",
            f"yes, at t = {_num(summary.get('diverged_at_s'))} s: "
            f"{_num(summary.get('divergence_reason'))}",
        ))
    else:
        rows.append(("diverged", "no"))
    wall = summary.get("wall_time_s")
    if wall is not None:
        rows.append(("wall time of the loop", f"{1e3 * wall:.1f} ms"))
    return rows


def result_html(result: "RunResult") -> str:
    """The notebook view of a RunResult: a summary table and the key figure (inline PNG)."""
    rows = "".join(
        f"<tr><th style='text-align:left;padding-right:1em'>{html.escape(k)}</th>"
        f"<td style='text-align:left'>{html.escape(v)}</td></tr>"
        for k, v in summary_rows(result.summary)
    )
    try:
        png = base64.b64encode(result.figure("png")).decode("ascii")
        fig = (
            "<img alt='key figure: object path, tracking error, transmissions' "
            f"style='max-width:100%' src='data:image/png;base64,{png}'/>"
        )
    except Exception as e:  # a notebook view never raises; it says why the figure is missing
        fig = f"<p><em>(no figure: {html.escape(str(e))})</em></p>"
    return (
        "<div class='etcoop-result'>"
        f"<table>{rows}</table>{fig}"
        "</div>"
    )


# ----------------------------------------------------------------------------- progress


class _Bar:
    """A ``f(done, total)`` callback that shows a tqdm bar, created on the first report that
    comes after ``delay`` seconds (so short work never imports tqdm)."""

    def __init__(self, desc: str, unit: str, delay: float) -> None:
        self.desc, self.unit, self.delay = desc, unit, delay
        self.start = time.monotonic()
        self.bar: Any = None
        self.disabled = False

    def __call__(self, done: int, total: int) -> None:
        if self.disabled:
            return
        if self.bar is None:
            if time.monotonic() - self.start < self.delay:
                return  # short work (or not yet long): no bar
            try:
                from tqdm.auto import tqdm
            except ImportError:
                self.disabled = True
                return
            self.bar = tqdm(total=total, desc=self.desc, unit=self.unit)
        if self.bar.total != total:
            self.bar.total = total
        self.bar.update(done - self.bar.n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


class Reporter:
    """Context manager giving the ``f(done, total)`` callback for a ``progress=`` argument
    (``None`` when nothing is to be reported)."""

    def __init__(self, progress: Progress, desc: str, unit: str) -> None:
        self.bar: Optional[_Bar] = None
        self.callback: Optional[Callable[[int, int], Any]] = None
        if progress is None or progress is True:
            self.bar = _Bar(desc, unit, 0.0 if progress is True else AUTO_DELAY_S)
            self.callback = self.bar
        elif progress is False:
            pass
        elif callable(progress):
            self.callback = progress
        else:
            raise TypeError(
                "progress: expected None, True, False or a callable f(done, total), "
                f"got {type(progress).__name__}"
            )

    def __enter__(self) -> Optional[Callable[[int, int], Any]]:
        return self.callback

    def __exit__(self, *exc: Any) -> None:
        if self.bar is not None:
            self.bar.close()
