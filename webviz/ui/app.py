"""The viser server: one Session per browser tab, nothing shared between them but the robot
they start with.

Shared state, deliberately: the starting arm (immutable) and the server itself. Each tab builds
its own panels and scene in ``on_client_connect`` (client.gui / client.scene), so two people
on one server never see each other's waypoints, method, playback or robot.
"""

from __future__ import annotations

import gc
import logging
import signal
import threading
import time
from pathlib import Path

import numpy as np
import viser

from ..arm import Arm, load_arm
from ..kinematics import fk
from . import client
from .model import start_pose
from .session import Session


class App:
    """A running server and its sessions, keyed by client id."""

    def __init__(self, server: viser.ViserServer, arm: Arm):
        self.server = server
        self.arm = arm
        self.sessions: dict[int, Session] = {}
        self._lock = threading.Lock()
        server.gui.configure_theme(
            show_share_button=False, control_width="large", titlebar_content=None
        )
        size = max(0.5, 2.0 * float(np.linalg.norm(fk(arm, start_pose(arm))[:3, 3])))
        server.initial_camera.position = (0.95 * size, -0.7 * size, 0.7 * size)
        server.initial_camera.look_at = (0.2 * size, 0.0, 0.35 * size)
        server.on_client_connect(self._connect)
        server.on_client_disconnect(self._disconnect)

    def _connect(self, client: viser.ClientHandle) -> None:
        session = Session(
            client,
            self.arm,
            notify=lambda title, body, color="red": client.add_notification(
                title, body, color=color, auto_close_seconds=8.0
            ),
            download=lambda name, data: client.send_file_download(
                name, data, save_immediately=True
            ),
        )
        with self._lock:
            self.sessions[client.client_id] = session

    def _disconnect(self, client: viser.ClientHandle) -> None:
        with self._lock:
            session = self.sessions.pop(client.client_id, None)
        if session is not None:
            session.close()
            threading.Thread(target=_give_back, args=(session,), daemon=True).start()

    @property
    def url(self) -> str:
        host = self.server.get_host()
        shown = "127.0.0.1" if host in ("0.0.0.0", "") else host
        return f"http://{shown}:{self.server.get_port()}"

    def stop(self) -> None:
        for session in list(self.sessions.values()):
            session.close()
        self.server.stop()


def start(host: str = "127.0.0.1", port: int = 8080, robot: Arm | str | Path | None = None) -> App:
    """Start the server (not blocking) and return the App. ``robot``: an Arm, or what
    ``load_arm`` takes (a URDF path or a robot name; default webviz's arm), loaded first."""
    arm = robot if isinstance(robot, Arm) else load_arm(robot)
    logging.getLogger("websockets").setLevel(logging.ERROR)
    server = client.server(host, port)
    app = App(server, arm)
    warm_icons()
    gc.collect()
    gc.freeze()  # what start-up made lives on: collections no longer walk it (plan latency)
    return app


# Every icon the panels show (tests/test_app.py checks the list against the code). viser reads
# an icon's SVG from its zip of 5000 icons the first time it is used, the zip's whole directory
# again for each one: about 20 ms an icon, 0.2-0.3 s of the first tab's start. start() reads
# them before any tab connects.
ICONS = (
    viser.Icon.ALERT_TRIANGLE,
    viser.Icon.ARROW_BACK_UP,
    viser.Icon.ARROW_FORWARD_UP,
    viser.Icon.CHART_DOTS,
    viser.Icon.CHART_LINE,
    viser.Icon.CHECK,
    viser.Icon.DOWNLOAD,
    viser.Icon.LAYOUT_COLUMNS,
    viser.Icon.MAP_PIN,
    viser.Icon.PLAYER_PAUSE,
    viser.Icon.PLAYER_PLAY,
    viser.Icon.ROBOT,
    viser.Icon.UPLOAD,
)


def warm_icons() -> None:
    """Read ICONS into viser's icon cache (a no-op if viser's private reader moved)."""
    try:
        from viser._icons import svg_from_icon
    except ImportError:
        return
    for icon in ICONS:
        svg_from_icon(icon)


def _give_back(session: Session) -> None:
    """Once a closed tab's threads are gone, hand the memory its arrays used back to the
    system (glibc keeps freed heap for reuse: a tab that planned 10^5 samples would otherwise
    leave the server hundreds of MB larger)."""
    session.wait_closed(5.0)
    gc.collect()
    try:
        import ctypes

        ctypes.CDLL("libc.so.6").malloc_trim(0)
    except (OSError, AttributeError):  # not glibc: nothing to trim
        pass


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def serve(host: str = "127.0.0.1", port: int = 8080, robot: Arm | str | Path | None = None) -> int:
    """Run the app until Ctrl-C. Prints the URL it really listens on."""
    app = start(host, port, robot)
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
