"""Tiles rendered in worker processes, so that every core runs Python and numpy at once.

Worker threads share one interpreter: numpy gives up the GIL inside each kernel and
takes it back after, and the tracer's kernels are short (thousands of rays), so two
threads spend their time handing the GIL to each other. Measured here
(``./whitted bench workers --percentage 400``, 1280x960, 2 cores): two threads
1.15-1.68x one thread, two processes 1.50-1.94x, start-up (0.15-0.2 s) included.

Each worker is a Python interpreter started from ``sys.executable`` (Blender's
bundled Python inside Blender) in isolated mode (``-I -S``: no ``PYTHON*``
variables, no site hooks that could print), given the parent's ``sys.path``; it
imports only the tracer (numpy and embreex, no bpy), holds its own copy of the
scene and its own Embree scene, and renders whole tiles with
:meth:`Renderer.trace_tile`, so its pixels are the in-process ones bit for bit.
The cost is memory: one scene and one BVH more per worker, hence the memory check
(:func:`memory.affordable`).

Parent and worker exchange pickled frames (an 8-byte little-endian length, then the
pickle) over the worker's stdin and stdout, written with unbuffered writes on the pipe.
The worker greets with ``GREETING`` before anything else; after that its own stdout is
moved onto stderr, so nothing it prints can reach the channel. Threads that write to
a worker block SIGPIPE first: Blender may leave it at its default action, which would
end Blender when a worker has died; blocked, the write fails with EPIPE instead.
"""

from __future__ import annotations

import os
import pickle
import signal
import struct
import subprocess
import sys
import threading
import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from dataclasses import replace
from typing import IO, Any

from .errors import RenderAborted
from .film import TileResult
from .memory import BAKED_TRIANGLE_BYTES, affordable, available_memory
from .scene import Scene
from .settings import RenderSettings
from .stats import Stats

GREETING = b"whitted1"  # a worker's first bytes on the channel
# What a worker process holds, for the memory check. Measured peaks: 76, 143 and 623 MB
# for flat grids of 0, 0.18 and 0.98 million triangles (64 px tiles, 4 samples); 4.5 GB
# for 9.9 million triangles instanced from one 4k-triangle mesh (a review's scratch test).
WORKER_BASE_BYTES = 100 << 20  # interpreter, numpy, embreex, tracer
WORKER_TRIANGLE_BYTES = BAKED_TRIANGLE_BYTES
WORKER_SAMPLE_BYTES = 3 << 10  # per camera sample of the largest tile being traced
START_TIMEOUT_S = 120.0  # a worker not ready by then counts as failed to start
_POLL_S = 0.05  # how often a starting pool asks whether to stop
_LENGTH = struct.Struct("<Q")
_MAX_FRAME = 1 << 40  # a longer length means the channel is corrupt
_READY, _TILE, _FAILED = "ready", "tile", "failed"

# Run by ``python -I -S -c`` in the worker. The parent packages of the tracer are
# registered as empty packages, so the tracer imports under the parent's module name
# (pickled scenes and results then name the same classes on both sides) without running
# the add-on's own ``__init__`` (which imports bpy).
_BOOTSTRAP = f"""
import os, pickle, struct, sys, types, importlib
channel_in, channel_out = os.fdopen(os.dup(0), "rb"), os.fdopen(os.dup(1), "wb")
os.dup2(2, 1)
channel_out.write({GREETING!r})
channel_out.flush()
(size,) = struct.unpack("<Q", channel_in.read(8))
path, package, directory = pickle.loads(channel_in.read(size))
sys.path[:] = path
parts = package.split(".")
for depth in range(1, len(parts)):
    name = ".".join(parts[:depth])
    module = types.ModuleType(name)
    module.__path__ = [os.path.dirname(directory)] if depth == len(parts) - 1 else []
    sys.modules[name] = module
try:
    serve = importlib.import_module(package + ".processes").serve
except BaseException:
    import traceback
    reply = pickle.dumps(({_FAILED!r}, traceback.format_exc()))
    channel_out.write(struct.pack("<Q", len(reply)) + reply)
    channel_out.flush()
    raise SystemExit(1)
serve(channel_in, channel_out)
"""


def _frame(message: Any) -> bytes:
    data = pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL)
    return _LENGTH.pack(len(data)) + data


def _send(stream: IO[bytes], message: Any) -> None:
    stream.write(_frame(message))
    stream.flush()


def _read_exactly(stream: IO[bytes], size: int) -> bytearray:
    """``size`` bytes from ``stream``, however many reads a pipe needs for them."""
    data = bytearray(size)
    view, done = memoryview(data), 0
    while done < size:
        count = stream.readinto(view[done:])
        if not count:
            raise EOFError("the channel closed")
        done += count
    return data


def _receive(stream: IO[bytes]) -> Any:
    (size,) = _LENGTH.unpack(_read_exactly(stream, _LENGTH.size))
    if size > _MAX_FRAME:
        raise EOFError("the channel is corrupt")
    return pickle.loads(_read_exactly(stream, size))


def _write_all(stream: IO[bytes], data: bytes) -> None:
    """All of ``data`` into an unbuffered ``stream`` (raw writes may take part of it)."""
    view = memoryview(data)
    while view:
        view = view[stream.write(view) :]


def _block_sigpipe() -> None:
    """Make this thread's writes to a closed pipe fail with EPIPE instead of a signal."""
    if hasattr(signal, "pthread_sigmask") and hasattr(signal, "SIGPIPE"):
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGPIPE})


def serve(channel_in: IO[bytes], channel_out: IO[bytes]) -> None:
    """The worker's loop: build a renderer from the first message, then render each tile
    received until the parent closes the channel."""
    from .renderer import Renderer

    try:
        scene, settings = _receive(channel_in)
        renderer = Renderer(scene, settings)
        for moment in renderer.moments:  # every instant's Embree scene, before saying ready
            _ = moment.integrator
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


def first_line(error: BaseException | str) -> str:
    """An error's first line, or its type's name when it has no message."""
    lines = str(error).strip().splitlines()
    return lines[0] if lines else type(error).__name__


def _failure(text: str) -> WorkerFailed:
    """The worker's traceback as an error whose first line says what went wrong."""
    lines = text.strip().splitlines()
    return WorkerFailed(f"{lines[-1] if lines else 'failed'} (in a worker process)\n{text}")


def worker_bytes(triangles: int, scene_bytes: int, tile_samples: int) -> int:
    """Estimated peak memory of one worker: ``triangles`` baked (instances counted), the
    scene pickled to ``scene_bytes`` (received, then unpickled), tiles of ``tile_samples``."""
    return (
        WORKER_BASE_BYTES
        + WORKER_TRIANGLE_BYTES * triangles
        + 2 * scene_bytes
        + WORKER_SAMPLE_BYTES * tile_samples
    )


def _stderr() -> int | None:
    """Where workers print: this process's stderr if it has one (else nowhere)."""
    try:
        sys.stderr.fileno()
    except (AttributeError, OSError, ValueError):
        return subprocess.DEVNULL
    return None


class _Worker:
    def __init__(self) -> None:
        flags = getattr(subprocess, "CREATE_NO_WINDOW", 0)  # no console window on Windows
        self.process = subprocess.Popen(
            [sys.executable, "-I", "-S", "-c", _BOOTSTRAP],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=_stderr(),
            bufsize=0,
            creationflags=flags,
        )
        self.ready: BaseException | bool = False  # True, or why the worker did not start

    def start(self, setup: list[bytes]) -> None:
        """Send the set-up frames and wait for the worker to say it is ready (a thread)."""
        _block_sigpipe()
        try:
            if _read_exactly(self.process.stdout, len(GREETING)) != GREETING:
                raise EOFError("the worker wrote something other than its greeting")
            for part in setup:
                _write_all(self.process.stdin, part)
            self.call()
            self.ready = True
        except Exception as error:  # noqa: BLE001 - the pool raises it as WorkerFailed
            self.ready = error

    def send(self, tile: tuple[int, int, int, int]) -> None:
        _write_all(self.process.stdin, _frame(tile))

    def call(self) -> Any:
        """The worker's next reply."""
        kind, value = _receive(self.process.stdout)
        if kind == _FAILED:
            raise _failure(value)
        return value

    def hang_up(self) -> None:
        """Close the channel to the worker: it ends once it has read everything."""
        try:
            self.process.stdin.close()  # unbuffered: nothing left to write here
        except OSError:
            pass

    def close(self) -> None:
        """Close the channel and wait for the worker to end (killed after 5 s)."""
        self.hang_up()
        try:
            self.process.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        self.process.stdout.close()


class ProcessPool:
    """``count`` worker processes rendering tiles of one scene, each fed by one thread.

    Fewer than ``count`` start when memory allows fewer (:func:`memory.affordable` of
    :func:`worker_bytes` for ``triangles`` baked and tiles of ``tile_samples``).
    Raises :class:`WorkerFailed` if fewer than two fit (of two or more), or a worker
    cannot start within ``START_TIMEOUT_S`` (no usable interpreter at ``sys.executable``,
    or the tracer fails to import there), and :class:`RenderAborted` if ``should_stop``
    says so while they start.
    """

    def __init__(
        self,
        scene: Scene | Sequence[Scene],
        settings: RenderSettings,
        count: int,
        should_stop: Callable[[], bool] | None = None,
        triangles: int = 0,
        tile_samples: int = 0,
    ) -> None:
        package = __name__.rpartition(".")[0]
        directory = os.path.dirname(os.path.abspath(__file__))
        job = pickle.dumps((scene, replace(settings, threads=1)), pickle.HIGHEST_PROTOCOL)
        setup = [_frame((list(sys.path), package, directory)), _LENGTH.pack(len(job)), job]
        worker = worker_bytes(triangles, len(job), tile_samples)
        fit = affordable(count, worker, available_memory())
        if fit < min(count, 2):  # one worker process is no better than a thread here
            raise WorkerFailed(f"not enough memory for 2 (about {worker / 2**30:.1f} GB each)")
        count = fit
        self._killed = threading.Event()
        self._workers: list[_Worker] = []
        starters: list[threading.Thread] = []
        try:
            for _ in range(count):
                try:
                    self._workers.append(_Worker())
                except OSError as error:
                    raise WorkerFailed(f"cannot run {sys.executable!r}: {error}") from error
            starters = [
                threading.Thread(target=worker.start, args=(setup,), daemon=True)
                for worker in self._workers
            ]
            for starter in starters:
                starter.start()
            deadline = time.monotonic() + START_TIMEOUT_S
            for starter in starters:
                while starter.is_alive():
                    if should_stop is not None and should_stop():
                        raise RenderAborted
                    if time.monotonic() > deadline:
                        raise WorkerFailed(f"not ready within {START_TIMEOUT_S:g} s")
                    starter.join(_POLL_S)
            for worker in self._workers:
                if worker.ready is not True:
                    raise WorkerFailed(first_line(worker.ready))
        except BaseException:
            self.kill()
            for starter in starters:  # none may write to a closed pipe's reused descriptor
                starter.join()
            self.close()
            raise

    @property
    def processes(self) -> list[subprocess.Popen]:
        """The workers' processes (to watch them; the pool ends them)."""
        return [worker.process for worker in self._workers]

    def stream(
        self, index: int, next_tile: Callable[[], tuple[int, int, int, int] | None]
    ) -> Iterator[tuple[TileResult, Stats]]:
        """Tiles from ``next_tile`` rendered by worker ``index``, as (result, stats), until
        ``next_tile`` returns None. The next tile is sent before the current one is read
        back, so the worker never waits for the parent between tiles. Run it in its own
        thread."""
        _block_sigpipe()
        worker = self._workers[index]
        try:
            sent = 0
            while True:
                while sent < 2 and (tile := next_tile()) is not None:
                    worker.send(tile)
                    sent += 1
                if not sent:
                    return
                yield worker.call()
                sent -= 1
        except (OSError, ValueError, EOFError, pickle.UnpicklingError) as error:
            if self._killed.is_set():
                raise RenderAborted from error
            raise WorkerFailed(f"a worker process ended: {error}") from error

    def kill(self) -> None:
        """Stop every worker at once (a cancelled render): their streams end in RenderAborted."""
        self._killed.set()
        for worker in self._workers:
            worker.process.kill()

    def close(self) -> None:
        """End the workers (once no thread reads from them any more), all at once."""
        for worker in self._workers:
            worker.hang_up()
        for worker in self._workers:
            worker.close()
