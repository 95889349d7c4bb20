"""What the commands print: cycles once, long paths abbreviated, the time line adds up."""

from __future__ import annotations

from reachavoid.grid.report.screen import format_path, format_play, time_line


def test_play_cycle_printed_once() -> None:
    play = [("P11", "P31"), ("P12", "P21"), ("P13", "P22"), ("P12", "P23"), ("P11", "P22"),
            ("P21", "P12")] + [("P11", "P22"), ("P21", "P12")] * 8
    text = format_play(play)
    assert text == ("P11/P31 -> P12/P21 -> P13/P22 -> P12/P23 -> P11/P22 -> P21/P12, "
                    "then repeats P11/P22 -> P21/P12")
    assert format_play([("A", "B"), ("C", "D")]) == "A/B -> C/D"


def test_long_path_abbreviated() -> None:
    cells = [f"P1_{j}" for j in range(1, 101)]
    text = format_path(cells)
    assert text.startswith("P1_1 -> ") and text.endswith("-> P1_100")
    assert "... (89 more) ..." in text and len(text) < 200
    assert format_path(cells[:5]) == " -> ".join(cells[:5])


def test_time_line_adds_up() -> None:
    stages = {"startup": 0.2, "solve": 1.0, "tiny": 0.001, "tiny2": 0.004, "other": 0.3}
    line = time_line(stages, 1.505)
    assert line.startswith("time: 1.50 s = startup 0.20 s + solve 1.00 s + other 0.30 s")
    assert "smaller stages 0.01 s" in line
