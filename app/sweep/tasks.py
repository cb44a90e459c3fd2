"""One run of a sweep = one task: `run_task(task) -> TaskResult`, the same function on a pool or a cluster.

A task runs the headless command of its input kind (`slamdesk sim --direct`,
`replay`, `log`) through that command's public `add_arguments` / `run`, in a
scratch folder on the worker, and returns the metrics and a map thumbnail as
data. The caller stores them in the task's own folder (`store_result`), so the
output folder need not be shared with the workers; the inputs must be (same
path on every worker, checked against the content hash in the task).

The key is a hash of the input's contents (or the scenario and its world and
drive files), the parameter overrides, the base parameter file, the backend and
the app version: a re-run of the same spec finds finished tasks by key.
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import importlib
import io
import json
import os
import socket
import tempfile
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from app.sweep import thumbs
from app.sweep.space import Setting
from app.sweep.spec import FileInput, Input, SimInput, SweepSpec

COMMAND_MODULES = {"sim": "app.commands.sim", "session": "app.commands.replay", "log": "app.commands.log"}
RUNS_DIR = "runs"


@dataclass(frozen=True, slots=True)
class Task:
    key: str
    input: Input
    backend: str
    overrides: Setting
    file_shas: tuple[str, ...]  # sha256 of every file the run reads, in `files_of` order (checked on the worker)
    base_params: str | None = None
    version: str = "unknown"

    @property
    def label(self) -> str:
        return self.input.label

    def value(self, name: str) -> object:
        return dict(self.overrides).get(name)


@dataclass(frozen=True, slots=True)
class TaskResult:
    key: str
    status: str  # "ok" | "failed"
    metrics: dict[str, Any] = field(default_factory=dict)
    thumbnail_png: bytes = b""
    wall_s: float = 0.0
    error: str = ""
    cached: bool = False  # read back from an earlier run of the sweep


def app_version() -> str:
    from app.commands.sim import app_version as version

    return version()


def plan(spec: SweepSpec) -> list[Task]:
    """Every run of the spec in spec order (input, backend, setting); duplicate keys run once."""
    version = app_version()
    shas: dict[str, str] = {}
    base = str(spec.base_params) if spec.base_params is not None else None
    tasks: dict[str, Task] = {}
    for item in spec.inputs:
        files = tuple(_cached_sha(p, shas) for p in files_of(item, base))
        for backend in spec.backends:
            for setting in spec.settings:
                key = task_key(item, files, backend, setting, version)
                tasks.setdefault(key, Task(key, item, backend, setting, files, base, version))
    return list(tasks.values())


def files_of(item: Input, base_params: str | None) -> list[str]:
    return input_files(item) + ([base_params] if base_params is not None else [])


def input_files(item: Input) -> list[str]:
    """The files a run reads: the world and drive files of a scenario, or the session / log (all files of a folder)."""
    if isinstance(item, SimInput):
        from drivers.sim.drive_script import DRIVES_DIR
        from drivers.sim.world import WORLDS_DIR

        world = Path(item.world) if Path(item.world).suffix else WORLDS_DIR / f"{item.world}.toml"
        drive = Path(item.drive) if Path(item.drive).suffix else DRIVES_DIR / world.stem / f"{item.drive}.toml"
        if not drive.is_file():
            drive = DRIVES_DIR / f"{item.drive}.toml"
        return [str(world.resolve()), str(drive.resolve())]
    path = Path(item.path)
    return sorted(str(p) for p in path.rglob("*") if p.is_file()) if path.is_dir() else [str(path)]


def task_key(item: Input, file_shas: tuple[str, ...], backend: str, setting: Setting, version: str) -> str:
    scenario: dict[str, Any] = {"kind": item.kind}
    if isinstance(item, SimInput):
        scenario.update(seconds=item.seconds, seed=item.seed)
    else:
        scenario["options"] = [list(o) for o in item.options]
    blob = {"input": scenario, "files": list(file_shas), "backend": backend,
            "params": [[n, v] for n, v in setting], "version": version}
    return hashlib.sha256(json.dumps(blob, sort_keys=True, default=str).encode()).hexdigest()[:16]


def file_sha(path: str) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


def _cached_sha(path: str, cache: dict[str, str]) -> str:
    if path not in cache:
        cache[path] = file_sha(path)
    return cache[path]


def run_task(task: Task) -> TaskResult:
    """Run one task in a scratch folder; any failure is returned as data, never raised."""
    start = time.perf_counter()
    try:
        _check_inputs(task)
        with tempfile.TemporaryDirectory(prefix="slamdesk-task-") as tmp:
            out = Path(tmp)
            _run_command(task, out)
            metrics = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
            png = thumbs.thumbnail_png(out)
    except (Exception, SystemExit) as error:  # a run's failure is a result of the sweep
        reason = f"{type(error).__name__}: {error}"
        tail = traceback.format_exc(limit=-3)
        return TaskResult(task.key, "failed", wall_s=time.perf_counter() - start, error=reason + "\n" + tail)
    return TaskResult(task.key, "ok", metrics, png, time.perf_counter() - start)


def _check_inputs(task: Task) -> None:
    """Built-in worlds and drives resolve on the worker; sessions, logs and parameter files need a shared path."""
    files = files_of(task.input, task.base_params)
    if len(files) != len(task.file_shas):
        raise ValueError(f"{task.input.label}: {len(files)} input files on this worker, {len(task.file_shas)} "
                         "on the client")
    for path, sha in zip(files, task.file_shas, strict=True):
        if not os.path.isfile(path):
            raise FileNotFoundError(f"{path} is not on this worker ({socket.gethostname()}); put inputs on a path "
                                    "that every worker shares")
        if file_sha(path) != sha:
            raise ValueError(f"{path} on this worker differs from the client's copy (content hash)")


def command_argv(task: Task, out: Path) -> list[str]:
    """The command line of the task's headless run (what `slamdesk sim|replay|log` would be given)."""
    item = task.input
    argv = ["--backend", task.backend, "--quiet", "--out", str(out)]
    if isinstance(item, SimInput):
        argv += ["--world", item.world, "--drive", item.drive, "--seconds", repr(item.seconds),
                 "--seed", str(item.seed), "--direct"]
    else:
        argv = [item.path, *argv, *_option_args(item)]
    if task.base_params is not None:
        argv += ["--params", task.base_params]
    for name, value in task.overrides:
        argv += ["--param", f"{name}={value if isinstance(value, str) else repr(value)}"]
    return argv


def _option_args(item: FileInput) -> list[str]:
    args: list[str] = []
    for name, value in item.options:
        flag = "--" + name.replace("_", "-")
        if isinstance(value, bool):
            args += [flag] if value else []
        else:
            args += [flag, str(value)]
    return args


def _run_command(task: Task, out: Path) -> None:
    module = importlib.import_module(COMMAND_MODULES[task.input.kind])
    parser = argparse.ArgumentParser(prog=f"slamdesk {task.input.kind}", exit_on_error=False)
    module.add_arguments(parser)
    args = parser.parse_args(command_argv(task, out))
    with contextlib.redirect_stdout(io.StringIO()):  # the command's one-line summary; metrics.json has it all
        status = int(module.run(args))
    if status != 0:
        raise RuntimeError(f"the {task.input.kind} run exited with status {status}")


def task_folder(out_dir: Path, key: str) -> Path:
    return out_dir / RUNS_DIR / key


def store_result(task: Task, result: TaskResult, out_dir: Path) -> None:
    """Write a result into the task's folder; metrics.json comes last (atomically): it marks the task done."""
    folder = task_folder(out_dir, task.key)
    folder.mkdir(parents=True, exist_ok=True)
    about = {"key": task.key, "input": task.label, "backend": task.backend, "params": dict(task.overrides),
             "base_params": task.base_params, "version": task.version, "status": result.status,
             "wall_s": round(result.wall_s, 3), "error": result.error}
    (folder / "task.json").write_text(json.dumps(about, indent=2, default=str) + "\n", encoding="utf-8")
    if result.status != "ok":
        (folder / "error.txt").write_text(result.error + "\n", encoding="utf-8")
        return
    (folder / "error.txt").unlink(missing_ok=True)
    if result.thumbnail_png:
        (folder / "thumb.png").write_bytes(result.thumbnail_png)
    partial = folder / "metrics.json.part"
    partial.write_text(json.dumps(result.metrics, indent=2, allow_nan=True) + "\n", encoding="utf-8")
    os.replace(partial, folder / "metrics.json")


def load_result(task: Task, out_dir: Path) -> TaskResult | None:
    """A finished task's result from its folder, or None when it has not finished."""
    folder = task_folder(out_dir, task.key)
    try:
        metrics = json.loads((folder / "metrics.json").read_text(encoding="utf-8"))
        about = json.loads((folder / "task.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    thumb = folder / "thumb.png"
    png = thumb.read_bytes() if thumb.is_file() else b""
    return TaskResult(task.key, "ok", metrics, png, float(about.get("wall_s", 0.0)), cached=True)
