"""The parser must keep up with the 15 ms stream on well under 5 % of a core."""

from app.benchmarks import oi


def test_parser_keeps_up_with_the_15ms_stream() -> None:
    result = oi.run()
    assert set(result) == {"oi_parse_us_per_frame", "oi_parse_cpu_pct_at_15ms"}
    assert 0.0 < result["oi_parse_cpu_pct_at_15ms"] < 5.0
