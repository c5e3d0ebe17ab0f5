"""Tiles rendered in worker processes, so that every core runs Python and numpy at once.

Worker threads share one interpreter: numpy gives up the GIL inside each kernel and
takes it back after, and the tracer's kernels are short (thousands of rays), so two
threads spend their time handing the GIL to each other. Measured here
(``./whitted bench threads``, 2 cores): two threads 0.98-1.33x one thread, two
processes 1.65-1.99x. Each worker is a Python interpreter started from
``sys.executable`` (Blender's bundled Python inside Blender) that imports only the
tracer (numpy and embreex, no bpy), holds its own copy of the scene and its own
Embree scene, and renders whole tiles with :meth:`Renderer.trace_tile`, so its
pixels are the in-process ones bit for bit. The cost is memory: about one scene and
one BVH more per worker.

Parent and worker exchange pickled frames (an 8-byte little-endian length, then the
pickle) over the worker's stdin and stdout; the worker moves its own stdout onto
stderr before importing anything, so a stray print cannot corrupt the channel.
"""

from __future__ import annotations

import os
import pickle
import struct
import subprocess
import sys
import threading
import traceback
from collections.abc import Callable, Iterator
from dataclasses import replace
from typing import IO, Any

from .errors import RenderAborted
from .film import TileResult
from .scene import Scene
from .settings import RenderSettings
from .stats import Stats

_LENGTH = struct.Struct("<Q")
_READY, _TILE, _FAILED = "ready", "tile", "failed"

# Run by ``python -c`` in the worker. The parent packages of the tracer are registered
# as empty packages, so the tracer imports under the parent's module name (pickled
# scenes and results then name the same classes on both sides) without running the
# add-on's own ``__init__`` (which imports bpy).
_BOOTSTRAP = """
import os, pickle, struct, sys, types, importlib
channel_in, channel_out = os.fdopen(os.dup(0), "rb"), os.fdopen(os.dup(1), "wb")
os.dup2(2, 1)
(size,) = struct.unpack("<Q", channel_in.read(8))
path, package, directory = pickle.loads(channel_in.read(size))
sys.path[:] = path
parts = package.split(".")
for depth in range(1, len(parts)):
    name = ".".join(parts[:depth])
    module = types.ModuleType(name)
    module.__path__ = [os.path.dirname(directory)] if depth == len(parts) - 1 else []
    sys.modules[name] = module
importlib.import_module(package + ".processes").serve(channel_in, channel_out)
"""


def _send(stream: IO[bytes], message: Any) -> None:
    data = pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(_LENGTH.pack(len(data)))
    stream.write(data)
    stream.flush()


def _receive(stream: IO[bytes]) -> Any:
    header = stream.read(_LENGTH.size)
    if len(header) < _LENGTH.size:
        raise EOFError("the channel closed")
    (size,) = _LENGTH.unpack(header)
    data = stream.read(size)
    if len(data) < size:
        raise EOFError("the channel closed inside a message")
    return pickle.loads(data)


def serve(channel_in: IO[bytes], channel_out: IO[bytes]) -> None:
    """The worker's loop: build a renderer from the first message, then render each tile
    received until the parent closes the channel."""
    from .renderer import Renderer

    try:
        scene, settings = _receive(channel_in)
        renderer = Renderer(scene, settings)
    except Exception:  # noqa: BLE001 - whatever failed, the parent gets the traceback
        _send(channel_out, (_FAILED, traceback.format_exc()))
        return
    _send(channel_out, (_READY, None))
    while True:
        try:
            tile = _receive(channel_in)
        except EOFError:
            return
        try:
            reply = (_TILE, renderer.trace_tile(tile))
        except Exception:  # noqa: BLE001 - the parent raises it as WorkerFailed
            reply = (_FAILED, traceback.format_exc())
        _send(channel_out, reply)


class WorkerFailed(RuntimeError):
    """A worker process could not start, or failed while rendering."""


class _Worker:
    def __init__(self) -> None:
        flags = getattr(subprocess, "CREATE_NO_WINDOW", 0)  # no console window on Windows
        self.process = subprocess.Popen(
            [sys.executable, "-c", _BOOTSTRAP],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            creationflags=flags,
        )

    def send_setup(self, setup: bytes) -> None:
        """Write the set-up frames (may block until the worker has read them)."""
        try:
            self.process.stdin.write(setup)
            self.process.stdin.flush()
        except OSError:
            pass  # the worker ended; its missing reply says so

    def call(self) -> Any:
        """The worker's next reply."""
        kind, value = _receive(self.process.stdout)
        if kind == _FAILED:
            raise WorkerFailed(f"worker process failed:\n{value}")
        return value

    def close(self) -> None:
        try:
            self.process.stdin.close()
        except OSError:
            pass
        try:
            self.process.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        self.process.stdout.close()


class ProcessPool:
    """``count`` worker processes rendering tiles of one scene, each fed by one thread.

    Raises :class:`WorkerFailed` if a worker cannot start (no usable interpreter at
    ``sys.executable``, or the tracer fails to import there).
    """

    def __init__(self, scene: Scene, settings: RenderSettings, count: int) -> None:
        package = __name__.rpartition(".")[0]
        directory = os.path.dirname(os.path.abspath(__file__))
        boot = pickle.dumps((list(sys.path), package, directory))
        job = pickle.dumps((scene, replace(settings, threads=1)), pickle.HIGHEST_PROTOCOL)
        setup = b"".join([_LENGTH.pack(len(boot)), boot, _LENGTH.pack(len(job)), job])
        self._killed = threading.Event()
        self._workers: list[_Worker] = []
        try:
            for _ in range(count):
                self._workers.append(_Worker())
            writers = [
                threading.Thread(target=worker.send_setup, args=(setup,), daemon=True)
                for worker in self._workers
            ]
            for writer in writers:
                writer.start()
            for worker in self._workers:
                worker.call()
        except (OSError, EOFError, WorkerFailed) as error:
            self.kill()
            self.close()
            raise WorkerFailed(f"worker processes did not start: {error}") from error

    def __len__(self) -> int:
        return len(self._workers)

    def stream(
        self, index: int, next_tile: Callable[[], tuple[int, int, int, int] | None]
    ) -> Iterator[tuple[TileResult, Stats]]:
        """Tiles from ``next_tile`` rendered by worker ``index``, as (result, stats), until
        ``next_tile`` returns None. The next tile is sent before the current one is read
        back, so the worker never waits for the parent between tiles."""
        worker = self._workers[index]
        try:
            sent = 0
            while True:
                while sent < 2 and (tile := next_tile()) is not None:
                    _send(worker.process.stdin, tile)
                    sent += 1
                if not sent:
                    return
                yield worker.call()
                sent -= 1
        except (OSError, EOFError) as error:
            if self._killed.is_set():
                raise RenderAborted from error
            raise WorkerFailed(f"worker process ended: {error}") from error

    def kill(self) -> None:
        """Stop every worker at once (a cancelled render): their streams end in RenderAborted."""
        self._killed.set()
        for worker in self._workers:
            worker.process.kill()

    def close(self) -> None:
        """End the workers (once no thread reads from them any more)."""
        for worker in self._workers:
            worker.close()
