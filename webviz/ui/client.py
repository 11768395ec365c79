"""The page the browser loads: viser's own single-file client, with webviz's few lines of
script (``lab.js``) added to its head.

viser serves its client from a directory (its ``client/build``, one ``index.html``); webviz
serves a copy of that page with ``lab.js`` injected, written once per process into a
temporary directory. What the script does, and why it must run in the page: arrow keys on a
focused slider stop rotating the camera; the plots' time cursor follows the playback time
(the server sends one number per frame, not the plots); and viser's transfer notice "File
uploaded successfully" is hidden, because webviz's own notification says whether the file
was accepted.

This reaches into viser's private ``infra.WebsockServer`` (the pinned minor version, 1.1);
``tests/test_browser_lab.py`` checks the script runs in the real page.
"""

from __future__ import annotations

import atexit
import shutil
import tempfile
import threading
from pathlib import Path

import viser
import viser.infra

_lock = threading.Lock()
_root: Path | None = None


def lab_script() -> str:
    return (Path(__file__).with_name("lab.js")).read_text(encoding="utf-8")


def client_root() -> Path:
    """A directory holding viser's index.html with lab.js in its head (made once)."""
    global _root
    with _lock:
        if _root is None or not (_root / "index.html").is_file():
            page = (Path(viser.__file__).parent / "client" / "build" / "index.html").read_text(
                encoding="utf-8"
            )
            head = page.index("</head>")
            root = Path(tempfile.mkdtemp(prefix="webviz-client-"))
            atexit.register(shutil.rmtree, root, True)
            (root / "index.html").write_text(
                page[:head] + "<script>" + lab_script() + "</script>" + page[head:],
                encoding="utf-8",
            )
            _root = root
        return _root


def server(host: str, port: int) -> viser.ViserServer:
    """A ViserServer whose page is ``client_root()``'s."""
    root = client_root()
    original = viser.infra.WebsockServer

    class _Server(original):  # type: ignore[misc, valid-type]
        def __init__(self, *args, **kwargs):
            kwargs["http_server_root"] = root
            super().__init__(*args, **kwargs)

    with _lock:
        viser.infra.WebsockServer = _Server
        try:
            return viser.ViserServer(host=host, port=port, verbose=False)
        finally:
            viser.infra.WebsockServer = original


def sent_check(target):
    """A function telling whether everything written to ``target`` (a ClientHandle, or the
    server: every client) until now has been taken from viser's send buffer into a batch,
    so that whatever is written next travels in a later batch; None where viser's private
    buffer is not found (another version), and the caller falls back on a pause."""
    try:
        if isinstance(target, viser.ClientHandle):
            buffer = target._websock_connection.get_message_buffer()
        else:
            buffer = target._websock_server.get_message_buffer()
        mark = buffer.message_counter - 1
        cursors = buffer.generator_cursors
    except AttributeError:
        return None
    return lambda: all(sent >= mark for sent in list(cursors.values()))
