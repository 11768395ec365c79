"""The session's two threads: the planner (requests coalesce: while a waypoint is dragged they
pile up and only the newest is planned, latest wins) and the playback clock (a fixed frame
rate, whatever a frame costs)."""

from __future__ import annotations

import threading
import time

FPS = 25.0  # playback frame rate (frames per second): the arm and the plots' cursor


class Planner:
    """Runs ``job()`` on its own thread whenever more has been requested than done. An
    exception in the job goes to ``on_error(exc)``; the thread keeps running."""

    def __init__(self, job, on_error, closed: threading.Event):
        self.job, self.on_error, self.closed = job, on_error, closed
        self.requested = 0
        self.planned = 0
        self._cv = threading.Condition()
        self._thread = threading.Thread(target=self._loop, daemon=True, name="webviz-plan")
        self._thread.start()

    def request(self) -> None:
        with self._cv:
            self.requested += 1
            self._cv.notify_all()

    def wake(self) -> None:
        with self._cv:
            self._cv.notify_all()

    def wait_idle(self, timeout: float = 10.0) -> bool:
        """Block until every requested plan is done."""
        end = time.monotonic() + timeout
        with self._cv:
            while self.planned < self.requested:
                left = end - time.monotonic()
                if left <= 0:
                    return False
                self._cv.wait(left)
        return True

    def _loop(self) -> None:
        while not self.closed.is_set():
            with self._cv:
                while self.planned >= self.requested and not self.closed.is_set():
                    self._cv.wait(0.5)
                target = self.requested
            if self.closed.is_set():
                return
            try:
                self.job()
            except Exception as exc:  # the server must keep running whatever happens
                self.on_error(exc)
            with self._cv:
                self.planned = max(self.planned, target)
                self._cv.notify_all()


class Player:
    """Calls ``tick(dt)`` FPS times a second until ``closed`` is set; ``tick`` returns False
    to stop for good (the tab went away)."""

    def __init__(self, tick, closed: threading.Event):
        self.tick, self.closed = tick, closed
        self._thread = threading.Thread(target=self._loop, daemon=True, name="webviz-play")
        self._thread.start()

    def _loop(self) -> None:
        last = next_frame = time.monotonic()
        while True:
            next_frame += 1.0 / FPS
            if self.closed.wait(max(0.0, next_frame - time.monotonic())):
                return
            now = time.monotonic()
            if now - next_frame > 1.0:  # fell far behind (a paused process): start afresh
                next_frame = now
            dt, last = now - last, now
            if not self.tick(dt):
                return
