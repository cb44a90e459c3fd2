"""Readers for public dataset logs (CARMEN, Mines ParisTech, DP-SLAM, UTIAS MRCLAM, Victoria Park, g2o).

Every reader is a source like the session replay: `open/close/__enter__` and a
typed `messages()` generator of the records the rest of the program uses
(`Scan`, `OdomDelta`, `LandmarkSighting`, `LaserMount`), in log order. A
malformed line raises `LogFormatError` naming the file and line; with
`lenient=True` it is skipped and counted in `reader.skipped` instead.
`drivers.logs.detect.open_log` picks the reader for a path.
"""
