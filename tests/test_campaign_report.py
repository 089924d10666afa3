"""The campaign's presentation layer (emc.campaign.summary, .plots, .page) on synthetic run
records: the figures are the hand-computed ones, summary.md and index.html show them, the
plots are real PNGs, and record text cannot inject HTML.

`make_record` and `campaign_records` build records with the run-record schema; the browser
test (test_campaign_browser.py) uses them too.
"""
from __future__ import annotations

import sys
from html.parser import HTMLParser
from pathlib import Path

import pytest

from emc.campaign import page, plots, summary

SCRIPT_MESSAGE = "<script>alert(1)</script> the stack raised " + "x" * 120
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def make_record(run: str, family: str, *, success: bool = True, reason: str = "finished",
                sim_time_s: float = 30.0, bound_s: float | None = 20.0, wall_time_s: float = 10.0,
                collisions: int = 0, tick_p99: float | None = 5.0, mean_err: float | None = None,
                max_err: float | None = None, trace: list[list[float]] | None = None, message: str = "",
                traceback: str | None = None, png: bool = True, video: bool = False) -> dict:
    """A run record: the contract's report plus the campaign keys. Hospital families get
    the hospital keys; `tick_p99=None` makes a run that never ticked."""
    challenge = "escape" if family == "escape" else "hospital"
    record = {
        "challenge": challenge, "world": f"{run}.json", "seed": int(run.rsplit("-", 1)[1]),
        "success": success, "reason": reason, "sim_time_s": sim_time_s, "wall_time_s": wall_time_s,
        "ticks": int(sim_time_s * 20), "collisions": collisions, "distance_m": sim_time_s * 0.5,
        "max_standstill_s": 1.0, "spoken": [{"t": 0.0, "text": "hello"}], "message": message,
        "tick_ms": None if tick_p99 is None else {"median": tick_p99 / 2, "p99": tick_p99, "max": tick_p99 * 2},
        "run": run, "family": family, "bound_s": bound_s,
        "time_over_bound": None if bound_s is None else sim_time_s / bound_s,
        "rtf": sim_time_s / wall_time_s,
        "randomized": {"laser": "pico", "profile": "ideal", "start": {"x": 1.0, "y": 2.0, "a": 0.5}},
        "files": {"report": f"runs/{run}.json", "png": f"runs/{run}.png" if png else None,
                  "video": f"runs/{run}.mp4" if video else None},
        "localization_trace": [] if challenge == "escape" else list(trace or []),
    }
    if challenge == "hospital":
        record.update(requested=[0, 1], visited=[0] if not success else [0, 1], door_requests=0, localization={
            "ticks": record["ticks"], "mean_pos_err_m": mean_err, "max_pos_err_m": max_err,
            "mean_heading_err_rad": None if mean_err is None else 0.01,
            "max_heading_err_rad": None if max_err is None else 0.05})
    if traceback is not None:
        record["traceback"] = traceback
    return record


def campaign_records() -> list[dict]:
    """Three won escape runs, a hospital run lost on a collision, an aborted hospital run
    (traceback, never ticked, never fitted, no bound, no picture, a <script> message) and a
    won 2019-hospital run."""
    return [
        make_record("escape-00000", "escape", sim_time_s=30.0, wall_time_s=10.0, tick_p99=5.0, video=True),
        make_record("escape-00001", "escape", sim_time_s=24.0, wall_time_s=6.0, tick_p99=6.0, collisions=1),
        make_record("escape-00002", "escape", sim_time_s=40.0, wall_time_s=20.0, tick_p99=4.0),
        make_record("hospital-00000", "hospital", success=False, reason="collision", sim_time_s=50.0,
                    bound_s=40.0, wall_time_s=25.0, tick_p99=7.0, collisions=2, mean_err=0.05, max_err=0.2,
                    trace=[[0.0, 0.01], [1.0, 0.2], [2.0, 0.05]], message="hit a wall | near door 1"),
        make_record("hospital-00001", "hospital", success=False, reason="aborted", sim_time_s=1.0,
                    bound_s=None, wall_time_s=2.0, tick_p99=None, message=SCRIPT_MESSAGE,
                    traceback="Traceback (most recent call last):\n  ValueError: <bad>", png=False),
        make_record("h2019-00000", "hospital_2019", sim_time_s=55.0, bound_s=50.0, wall_time_s=11.0,
                    tick_p99=3.0, mean_err=0.03, max_err=0.08, trace=[[0.0, 0.02], [1.0, 0.08]]),
    ]


@pytest.mark.parametrize("value, text", [
    (1.85, "1.85"), (0.04, "0.0400"), (1234.5, "1230"), (2.0, "2.00"), (66.6667, "66.7"),
    (-0.5, "-0.500"), (0.0, "0"), (None, "n/a")])
def test_format_figure_keeps_three_significant_digits(value, text):
    assert summary.format_figure(value) == text


def test_number_rejects_what_is_not_a_finite_number():
    assert summary.number(3) == 3.0
    for value in (None, True, "3", float("inf"), float("nan")):
        assert summary.number(value) is None


def test_summarize_gives_the_hand_computed_figures():
    figures = summary.summarize(campaign_records())
    assert figures["runs"] == 6 and figures["wins"] == 4
    assert figures["win_pct"] == pytest.approx(200 / 3)
    assert figures["losses_by_reason"] == {"aborted": 1, "collision": 1}
    assert (figures["collisions_total"], figures["runs_with_collisions"]) == (3, 2)
    # Won ratios 1.5, 1.2, 2.0, 1.1: the lost hospital run's 1.25 does not count.
    ratio = figures["time_over_bound"]
    assert ratio["n"] == 4 and ratio["median"] == pytest.approx(1.35)
    assert ratio["p90"] == pytest.approx(1.85)  # linear: 1.5 + 0.7 * (2.0 - 1.5)
    assert (ratio["worst"], ratio["worst_run"]) == (pytest.approx(2.0), "escape-00002")
    loc = figures["localization"]  # the aborted run never fitted: its nulls are left out
    assert loc["n"] == 2 and loc["median_mean_pos_err_m"] == pytest.approx(0.04)
    assert (loc["max_pos_err_m"], loc["max_run"]) == (pytest.approx(0.2), "hospital-00000")
    tick = figures["tick_p99_ms"]  # the aborted run never ticked
    assert tick["n"] == 5 and tick["median"] == pytest.approx(5.0)
    assert (tick["worst"], tick["worst_run"]) == (pytest.approx(7.0), "hospital-00000")
    rtf = figures["rtf"]  # 3, 4, 2, 2, 0.5, 5
    assert rtf["n"] == 6 and rtf["median"] == pytest.approx(2.5)
    assert (rtf["min"], rtf["min_run"]) == (pytest.approx(0.5), "hospital-00001")
    assert [(f["family"], f["runs"], f["wins"]) for f in figures["families"]] == [
        ("escape", 3, 3), ("hospital", 2, 0), ("hospital_2019", 1, 1)]
    by_family = {f["family"]: f for f in figures["families"]}
    assert by_family["escape"]["median_time_over_bound"] == pytest.approx(1.5)
    assert by_family["hospital"]["win_pct"] == 0 and by_family["hospital"]["median_time_over_bound"] is None
    assert [(lost["run"], lost["reason"], lost["report"]) for lost in figures["lost"]] == [
        ("hospital-00000", "collision", "runs/hospital-00000.json"),
        ("hospital-00001", "aborted", "runs/hospital-00001.json")]


def test_summarize_of_no_runs_and_of_all_lost_has_no_figures():
    empty = summary.summarize([])
    assert empty["runs"] == 0 and empty["win_pct"] is None and empty["families"] == [] and empty["lost"] == []
    assert empty["time_over_bound"]["median"] is None and empty["rtf"]["min_run"] is None
    lost = summary.summarize(campaign_records()[3:5])
    assert lost["wins"] == 0 and lost["win_pct"] == 0
    assert lost["time_over_bound"] == {"n": 0, "median": None, "p90": None, "worst": None, "worst_run": None}


def test_summary_md_shows_the_figures_and_lists_lost_runs(tmp_path):
    path = summary.write_summary(campaign_records(), tmp_path, command="python -m emc.campaign --runs 6")
    assert path == tmp_path / "summary.md"
    text = path.read_text()
    for expected in ("python -m emc.campaign --runs 6", "| runs | 6 |", "| won | 4 (66.7%) |",
                     "3 in 2 runs", "median 1.35, 90th percentile 1.85, worst 2.00 (escape-00002)",
                     "median of run means 4.00 cm, max 20.0 cm (hospital-00000)",
                     "median 5.00 ms, worst 7.00 ms (hospital-00000)", "median 2.50, min 0.500 (hospital-00001)",
                     "| aborted | 1 |", "| collision | 1 |",
                     "| escape | 3 | 3 (100%) | 1.50 |", "| hospital | 2 | 0 (0%) | n/a |",
                     "| hospital-00000 | hospital | collision | hit a wall \\| near door 1 | "
                     "[report](runs/hospital-00000.json) |",
                     "[report](runs/hospital-00001.json)"):
        assert expected in text
    lost_rows = [line for line in text.splitlines() if "[report](" in line]
    assert len(lost_rows) == 2
    # The message is cut at 100 characters, and its markup is escaped for markdown viewers.
    x_kept = summary.MESSAGE_PREVIEW_CHARS - len(SCRIPT_MESSAGE.rstrip("x"))
    assert "raised " + "x" * x_kept + " |" in text
    assert "\\<script\\>alert(1)\\</script\\>" in text and "<script>" not in text
    assert summary.write_summary(campaign_records(), tmp_path, command="python -m emc.campaign --runs 6") \
        .read_text() == text  # deterministic


def test_summary_md_of_no_runs_says_so(tmp_path):
    text = summary.write_summary([], tmp_path).read_text()
    assert "| runs | 0 |" in text and "No run was lost." in text and "No runs." in text
    assert "Command" not in text


def _read_png(path: Path):
    import matplotlib.image

    assert path.read_bytes()[:len(PNG_SIGNATURE)] == PNG_SIGNATURE
    return matplotlib.image.imread(path)


def test_plots_are_pngs_of_the_figure_size(tmp_path):
    written = plots.write_plots(campaign_records(), tmp_path)
    assert [p.name for p in written] == ["win_rate.png", "time_over_bound.png", "localization_worst.png"]
    width, height = (round(inches * plots.DPI) for inches in plots.FIGURE_SIZE_IN)
    for path in written:
        assert path.parent == tmp_path / "plots"
        image = _read_png(path)
        assert image.shape[:2] == (height, width)
        assert image[..., :3].std() > 0.05  # something was drawn on the white canvas


def test_worst_localized_run_is_the_hospital_run_with_the_largest_max_error():
    record, max_err = plots.worst_localized(campaign_records())
    assert record["run"] == "hospital-00000" and max_err == pytest.approx(0.2)
    # Without figures, the trace's own maximum decides.
    runs = [make_record("hospital-00007", "hospital", trace=[[0.0, 0.3]]),
            make_record("hospital-00008", "hospital", trace=[[0.0, 0.1], [1.0, None]])]
    assert plots.worst_localized(runs)[0]["run"] == "hospital-00007"


def test_plots_without_data_are_not_written(tmp_path):
    assert plots.write_plots([], tmp_path) == []
    assert list((tmp_path / "plots").iterdir()) == []
    escape_lost = [make_record("escape-00003", "escape", success=False, reason="timeout")]
    assert [p.name for p in plots.write_plots(escape_lost, tmp_path)] == ["win_rate.png"]


def test_plots_without_matplotlib_say_how_to_install_it(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # makes `import matplotlib` fail
    with pytest.raises(RuntimeError, match=r"pip install \.\[plots\]"):
        plots.write_plots(campaign_records(), tmp_path)


class _RunRows(HTMLParser):
    """Collects the attributes of the page's run rows, thumbnails, links and select options."""

    def __init__(self) -> None:
        super().__init__()
        self.rows: list[dict] = []
        self.thumbs: list[dict] = []
        self.videos: list[str] = []
        self.options: dict[str, list[str]] = {}
        self._select: str | None = None

    def handle_starttag(self, tag: str, attrs: list) -> None:
        attributes = dict(attrs)
        classes = (attributes.get("class") or "").split()
        if tag == "tr" and "run" in classes:
            self.rows.append(attributes)
        elif tag == "img" and "thumb" in classes:
            self.thumbs.append(attributes)
        elif tag == "a" and "video" in classes:
            self.videos.append(attributes["href"])
        elif tag == "select":
            self._select = attributes["id"]
            self.options[self._select] = []
        elif tag == "option" and self._select:
            self.options[self._select].append(attributes["value"])


def test_index_has_a_row_per_run_with_its_data(tmp_path):
    plots.write_plots(campaign_records(), tmp_path)
    path = page.write_index(campaign_records(), tmp_path)
    assert path == tmp_path / "index.html"
    text = path.read_text()
    parser = _RunRows()
    parser.feed(text)
    assert [row["data-run"] for row in parser.rows] == [r["run"] for r in campaign_records()]
    by_run = {row["data-run"]: row for row in parser.rows}
    assert by_run["escape-00000"]["data-ratio"] == "1.5" and by_run["hospital-00001"]["data-ratio"] == ""
    assert by_run["hospital-00000"]["data-family"] == "hospital"
    assert by_run["hospital-00000"]["data-reason"] == "collision"
    assert parser.options == {"family": ["", "escape", "hospital", "hospital_2019"],
                              "reason": ["", "aborted", "collision", "finished"]}
    with_png = [r["run"] for r in campaign_records() if r["files"]["png"]]
    assert [t["src"] for t in parser.thumbs] == [f"runs/{run}.png" for run in with_png]
    assert all(t["loading"] == "lazy" for t in parser.thumbs)
    assert parser.videos == ["runs/escape-00000.mp4"]  # the only run with a video
    for expected in ('id="min-ratio"', 'id="search"', '<table id="runs">', 'data-key="ratio"',
                     '<span id="shown">6 of 6 runs shown</span>', "4 (66.7%)", 'src="plots/win_rate.png"',
                     'src="plots/localization_worst.png"'):
        assert expected in text
    assert "http://" not in text and "https://" not in text  # self-contained: nothing fetched


def test_index_escapes_record_text(tmp_path):
    text = page.write_index(campaign_records(), tmp_path).read_text()
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in text
    assert "<script>alert(1)" not in text
    assert "ValueError: &lt;bad&gt;" in text  # the traceback too
    assert text.count("<script>") == 1  # the page's own


def test_index_of_no_runs_is_a_page_with_an_empty_table(tmp_path):
    text = page.write_index([], tmp_path).read_text()
    parser = _RunRows()
    parser.feed(text)
    assert parser.rows == [] and parser.options == {"family": [""], "reason": [""]}
    assert "0 of 0 runs shown" in text and "<img" not in text
