"""The extraction corpus is split: report characters are never tune characters, and its
renderings vary the way a new user's drawings do."""

from __future__ import annotations

import numpy as np
import pytest

from planners.extract_corpus import (
    CORPUS,
    KAI_REPORT_CHARS,
    KAI_TUNE_CHARS,
    LINE_REPORT_CHARS,
    LINE_TUNE_CHARS,
    REPORT_CHARS,
    TUNE_CHARS,
    kai_corpus,
    split_corpus,
)
from planners.ground_truth import varied_kanji_drawing


@pytest.fixture(autouse=True)
def _kanjivg() -> None:
    """Skip only when the optional ``kanjivg`` data is not installed; any other failure of
    :func:`kanjivg_dir` is a bug and fails the tests."""
    from planners.ground_truth import kanjivg_dir
    from robodraw_core.errors import MissingExtraError

    try:
        kanjivg_dir()
    except MissingExtraError:
        pytest.skip("kanjivg not installed")


def test_the_splits_share_no_character() -> None:
    tune = set(TUNE_CHARS) | set(KAI_TUNE_CHARS) | set(LINE_TUNE_CHARS)
    report = set(REPORT_CHARS) | set(KAI_REPORT_CHARS) | set(LINE_REPORT_CHARS)
    assert not tune & report
    assert len(set(REPORT_CHARS)) >= 80 and len(set(KAI_REPORT_CHARS)) >= 50


def test_the_tune_line_drawings_outnumber_the_report_ones_and_the_report_lists_are_fixed() -> None:
    import hashlib

    # choices on the line drawings are made on several times the report's count of them
    assert len(set(LINE_TUNE_CHARS)) >= 3 * len(set(LINE_REPORT_CHARS))
    assert len(set(KAI_TUNE_CHARS)) >= len(set(KAI_REPORT_CHARS))
    # KanjiVG too: the tune set is several times the report's, the old tune set leading it
    assert len(set(TUNE_CHARS)) >= 3 * len(set(REPORT_CHARS))
    assert TUNE_CHARS.startswith(CORPUS)
    # the old tune characters lead the enlarged lists (their renderings are unchanged)
    assert LINE_TUNE_CHARS.startswith(KAI_TUNE_CHARS[:33])
    # enlarging the tune side left the report split's characters as they were
    lists = REPORT_CHARS + "|" + KAI_REPORT_CHARS + "|" + LINE_REPORT_CHARS
    assert hashlib.sha256(lists.encode()).hexdigest()[:16] == "392cad7ad7aa8b1e"


def test_varied_renderings_cover_the_stated_ranges_and_are_reproducible() -> None:
    widths = [varied_kanji_drawing("木", np.random.default_rng(s)).width for s in range(40)]
    assert 3.0 <= min(widths) < 4.5 and 10.5 < max(widths) <= 12.0
    a = split_corpus("report", chars="丁了")
    b = split_corpus("report", chars="了")
    assert np.array_equal(a[1].gray, b[0].gray)  # per-character generators: a subset renders the same
    t = split_corpus("tune", chars="木")[0]
    r = varied_kanji_drawing("木", np.random.default_rng([2, ord("木")]))
    assert not np.array_equal(t.gray, r.gray)  # the splits draw from different seeds
    # blurred: grey levels between ink and paper are present
    assert ((t.gray > 30) & (t.gray < 220)).sum() > 100


def test_ends_overshoot_or_stop_short_of_the_stroke_they_meet() -> None:
    # 丁: the hook's top meets the bar; over many renderings it lands both above and below
    # the bar's centreline
    offs = []
    for s in range(30):
        sd = varied_kanji_drawing("丁", np.random.default_rng(s))
        bar, stem = sd.strokes[0], sd.strokes[1]
        top = stem[np.argmin(stem[:, 1])]
        y_bar = np.interp(top[0], bar[:, 0], bar[:, 1])
        offs.append((y_bar - top[1]) / sd.width)  # > 0: overshoots above the bar
    offs = np.array(offs)
    assert (offs > 0.3).any() and (offs < -0.1).any() and (np.abs(offs) < 1.2).all()


def test_kai_corpus_is_empty_without_the_data(monkeypatch: pytest.MonkeyPatch, tmp_path) -> None:
    monkeypatch.setenv("ROBODRAW_HANZI_DATA", str(tmp_path))
    monkeypatch.setenv("HOME", str(tmp_path))
    assert kai_corpus("report") == []
    with pytest.raises(ValueError, match="split"):
        kai_corpus("validation")


def test_the_line_drawings_are_their_own_report_characters_and_none_is_held_out() -> None:
    from planners import bench, stroke_bench
    from planners.reserved import check_unreserved, is_reserved

    every = (TUNE_CHARS + REPORT_CHARS + KAI_TUNE_CHARS + KAI_REPORT_CHARS + LINE_REPORT_CHARS
             + LINE_TUNE_CHARS + stroke_bench.BENCH_CHARS + stroke_bench.REPORT_CHARS + bench.ORDER_TUNE_CHARS
             + bench.ORDER_REPORT_CHARS)
    assert not any(is_reserved(c) for c in every)
    tune = set(TUNE_CHARS) | set(KAI_TUNE_CHARS) | set(LINE_TUNE_CHARS)
    assert not set(LINE_REPORT_CHARS) & (tune | set(REPORT_CHARS) | set(KAI_REPORT_CHARS))
    # nor is any report character of the other suites a tune line drawing
    assert not set(LINE_TUNE_CHARS) & set(stroke_bench.REPORT_CHARS + bench.ORDER_REPORT_CHARS)
    assert len(set(LINE_REPORT_CHARS)) >= 80
    # a held-out character (known here only by its digest) is refused by every corpus
    held = next(chr(c) for c in range(0x4E00, 0xA000) if is_reserved(chr(c)))
    with pytest.raises(ValueError, match="held-out"):
        check_unreserved("口" + held, "test")
    with pytest.raises(ValueError, match="held-out"):
        split_corpus("report", chars=held)
