"""`slamdesk info FILE.mcap`: what a session holds: duration, topics, message counts and parameters."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from core.params import SlamParams, params_to_toml
from drivers.session import SessionReader, open_session, topics


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("session", type=Path, help="session file (.mcap) recorded by SlamDesk")
    parser.add_argument("--json", action="store_true", help="one JSON object instead of text")


def run(args: argparse.Namespace) -> int:
    with open_session(args.session) as session:
        report = describe(session)
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(render(report))
    return 0


def describe(session: SessionReader) -> dict[str, Any]:
    """Everything `info` shows; reading every chunk also checks the whole file (a damaged chunk raises)."""
    topic_list = session.topics()
    counts = {t.name: t.count for t in topic_list}
    changes, events = session.annotations()
    size = session.path.stat().st_size
    frames = counts.get(topics.FRAME.name, 0)
    images = counts.get(topics.DEPTH.name, 0)
    minutes = session.duration_s / 60.0
    return {
        "file": str(session.path),
        "complete": session.complete,
        "damage": session.damage,
        "source": session.source,
        "app_version": session.app_version,
        "created_utc": session.header.get("created_utc"),
        "format": f"{session.header.get('format')} v{session.header.get('format_version')}",
        "metadata": session.metadata,
        "duration_s": round(session.duration_s, 3),
        "frames": frames,
        "frames_without_image": frames - images,
        "size_mb": round(size / 1e6, 2),
        "mb_per_min": round(size / 1e6 / minutes, 1) if minutes > 0 else None,
        "chunks": session.chunk_count,
        "intrinsics": session.header.get("intrinsics"),
        "topics": [{"topic": t.name, "type": t.msgtype, "count": t.count} for t in topic_list],
        "params": session.params.to_dict(),
        "param_changes": [{"stamp_s": c.stamp_s - session.start_stamp_s, "changed": _changed(prev.params, c.params)}
                          for prev, c in zip(changes, changes[1:], strict=False)],
        "events": [{"stamp_s": e.stamp_s - session.start_stamp_s, "kind": e.kind, "text": e.text} for e in events],
    }


def _changed(before: SlamParams, after: SlamParams) -> dict[str, Any]:
    a, b = before.to_dict(), after.to_dict()
    return {f"{s}.{k}": [a[s][k], v] for s, values in b.items() for k, v in values.items() if a[s][k] != v}


def render(report: dict[str, Any]) -> str:
    status = "complete" if report["complete"] else "unfinished recording (no index at the end)"
    if report["damage"]:
        status += f"; readable up to the damage: {report['damage']}"
    k = report["intrinsics"] or {}
    lines = [
        f"session   {report['file']} ({status})",
        f"source    {report['source']}",
        f"recorded  SlamDesk {report['app_version']}, {report['created_utc']}, {report['format']}",
        f"duration  {report['duration_s']:.2f} s, {report['frames']} frames"
        f" ({report['frames_without_image']} without depth image: dropped while recording)",
        f"size      {report['size_mb']:.1f} MB in {report['chunks']} chunks"
        + (f", {report['mb_per_min']:.1f} MB/min" if report["mb_per_min"] else ""),
        f"camera    {k.get('width_px')}x{k.get('height_px')} px, fx {k.get('fx_px', 0):.1f} fy {k.get('fy_px', 0):.1f}"
        f" cx {k.get('cx_px', 0):.1f} cy {k.get('cy_px', 0):.1f}",
    ]
    if report["metadata"]:
        lines.append("metadata  " + ", ".join(f"{key}={_short(v)}" for key, v in report["metadata"].items()))
    width = max(len(t["topic"]) for t in report["topics"])
    type_width = max(len(t["type"]) for t in report["topics"])
    lines.append("topics")
    lines += [f"  {t['topic']:<{width}}  {t['type']:<{type_width}}  {t['count']:>7}" for t in report["topics"]]
    lines.append("parameters in force at the start")
    toml = params_to_toml(SlamParams.from_dict(report["params"]))
    lines += ["  " + line if line else "" for line in toml.splitlines()]
    changes = report["param_changes"]
    lines.append(f"parameter changes: {len(changes) or 'none'}")
    lines += [f"  {c['stamp_s']:8.2f} s  " + ", ".join(f"{n} {old} -> {new}" for n, (old, new) in c["changed"].items())
              for c in changes]
    events = report["events"]
    lines.append(f"events: {len(events) or 'none'}")
    lines += [f"  {e['stamp_s']:8.2f} s  {e['kind']}: {e['text']}" for e in events[:20]]
    if len(events) > 20:
        lines.append(f"  ... and {len(events) - 20} more")
    return "\n".join(lines)


def _short(value: Any) -> str:
    text = json.dumps(value)
    return text if len(text) <= 40 else text[:37] + "..."
