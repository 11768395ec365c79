"""The viser server: one Session per browser tab, nothing shared between them but the arm.

Shared state, deliberately: the arm model (immutable) and the server itself. Each tab builds
its own panels and scene in ``on_client_connect`` (client.gui / client.scene), so two people
on one server never see each other's waypoints, method or playback.
"""

from __future__ import annotations

import logging
import signal
import threading
import time
from pathlib import Path

import viser

from ..arm import Arm, load_arm
from .session import Session


class App:
    """A running server and its sessions, keyed by client id."""

    def __init__(self, server: viser.ViserServer, arm: Arm):
        self.server = server
        self.arm = arm
        self.sessions: dict[int, Session] = {}
        self._lock = threading.Lock()
        server.gui.configure_theme(show_share_button=False, control_width="large",
                                   titlebar_content=None)
        server.initial_camera.position = (0.48, -0.36, 0.36)
        server.initial_camera.look_at = (0.1, 0.0, 0.2)
        server.on_client_connect(self._connect)
        server.on_client_disconnect(self._disconnect)

    def _connect(self, client: viser.ClientHandle) -> None:
        session = Session(
            client, self.arm,
            notify=lambda title, body: client.add_notification(
                title, body, color="red", auto_close_seconds=8.0),
            download=lambda name, data: client.send_file_download(name, data,
                                                                  save_immediately=True))
        with self._lock:
            self.sessions[client.client_id] = session

    def _disconnect(self, client: viser.ClientHandle) -> None:
        with self._lock:
            session = self.sessions.pop(client.client_id, None)
        if session is not None:
            session.close()

    @property
    def url(self) -> str:
        host = self.server.get_host()
        shown = "127.0.0.1" if host in ("0.0.0.0", "") else host
        return f"http://{shown}:{self.server.get_port()}"

    def stop(self) -> None:
        for session in list(self.sessions.values()):
            session.close()
        self.server.stop()


def start(host: str = "127.0.0.1", port: int = 8080, urdf: str | Path | None = None) -> App:
    """Start the server (not blocking) and return the App; the arm is loaded first."""
    arm = load_arm(urdf)
    logging.getLogger("websockets").setLevel(logging.ERROR)
    server = viser.ViserServer(host=host, port=port, verbose=False)
    return App(server, arm)


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def serve(host: str = "127.0.0.1", port: int = 8080, urdf: str | Path | None = None) -> int:
    """Run the app until Ctrl-C. Prints the URL it really listens on."""
    app = start(host, port, urdf)
    print(f"webviz is running at {app.url}  (Ctrl-C to stop)", flush=True)
    signal.signal(signal.SIGTERM, _interrupt)  # `kill` stops it as cleanly as Ctrl-C
    try:
        while True:
            time.sleep(0.5)
    except KeyboardInterrupt:
        print("\nwebviz: stopping", flush=True)
    finally:
        app.stop()
    return 0
