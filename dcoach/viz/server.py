"""A rerun web viewer served from this machine, listening on one chosen address (loopback by default),
and a rerun viewer window, each in a child process that ends with this one.

rerun's Python SDK serves its gRPC and web-viewer servers on every network interface and takes no
address; the rerun CLI takes `--bind`. So a served session runs the rerun program (`rerun
--serve-web --bind ADDRESS`) as a child process and connects its recording to that server, which
keeps the data for viewers that connect late. The program is run itself, not through `python -m
rerun`, whose Python wrapper would be the child and leave the server running when it is killed.
"""

from __future__ import annotations

import ipaddress
import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from urllib.parse import quote

from dcoach.errors import DeviceError
from dcoach.processes import child_process, end_process
from dcoach.viz.target import check_bind_address

STARTUP_SECONDS = 30.0
"""How long the server may take to start listening [s]."""
VIEWER_PORT = 9876
"""Where rerun's own `spawn` looks for a viewer, and starts one (on 127.0.0.1)."""


def rerun_executable() -> Path:
    """The rerun program that rerun-sdk installs (RERUN_CLI_PATH overrides it, as for `rerun` itself)."""
    if os.environ.get("RERUN_CLI_PATH"):
        return Path(os.environ["RERUN_CLI_PATH"])
    import rerun_cli
    path = Path(rerun_cli.__file__).parent / ("rerun.exe" if sys.platform.startswith("win") else "rerun")
    if not path.exists():
        raise DeviceError(f"the rerun program is missing from {path.parent}: reinstall rerun-sdk")
    return path


def free_port(address: str) -> int:
    """A TCP port that is free on `address` now."""
    family = socket.AF_INET6 if ipaddress.ip_address(address).version == 6 else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        probe.bind((address, 0))
        return probe.getsockname()[1]


def connect_host(address: str) -> str:
    """The host to connect to for a server bound to `address` (a wildcard: loopback)."""
    ip = ipaddress.ip_address(address)
    if ip.is_unspecified:
        return "::1" if ip.version == 6 else "127.0.0.1"
    return address


def _url_host(host: str) -> str:
    return f"[{host}]" if ipaddress.ip_address(host).version == 6 else host


def viewer_urls(bind: str, grpc_port: int, web_port: int) -> tuple[str, str]:
    """(the gRPC URL a recording connects to, the web viewer's page) for servers bound to `bind`.
    The page asks for the WebGL renderer, which works on machines without a GPU, where the default
    WebGPU renderer may not. For a wildcard both name loopback, which works on this machine."""
    host = _url_host(connect_host(bind))
    grpc_url = f"rerun+http://{host}:{grpc_port}/proxy"
    return grpc_url, f"http://{host}:{web_port}/?url={quote(grpc_url, safe=':/')}&renderer=webgl"


def _listening(host: str, port: int) -> bool:
    try:
        with socket.create_connection((host, port), timeout=1.0):
            return True
    except OSError:
        return False


class RerunProcess:
    """The rerun program in a child process that dies with this one; its stderr kept in a file (a
    full pipe would stall it) for the message when it fails to start."""

    def __init__(self, what: str, args: list[str], host: str, ports: tuple[int, ...]):
        self.what = what
        self._log = tempfile.TemporaryFile()
        # In its own process group: Ctrl-C in a terminal signals the whole foreground group, and a
        # server gone before the recording disconnects makes the SDK print transport errors.
        self.process = child_process([str(rerun_executable()), *args], stdin=subprocess.DEVNULL,
                                     stdout=subprocess.DEVNULL, stderr=self._log, process_group=0)
        try:
            self._wait_until_listening(host, ports)
        except BaseException:
            self.close()
            raise

    def _wait_until_listening(self, host: str, ports: tuple[int, ...]) -> None:
        deadline = time.monotonic() + STARTUP_SECONDS
        for port in ports:
            while not _listening(host, port):
                if self.process.poll() is not None:
                    self._log.seek(0)
                    error = self._log.read().decode(errors="replace").strip()
                    raise DeviceError(f"the {self.what} could not start: "
                                      f"{error.splitlines()[-1] if error else f'it exited ({self.process.returncode})'}")
                if time.monotonic() > deadline:
                    raise DeviceError(f"the {self.what} did not listen on {host}:{port} within {STARTUP_SECONDS:g} s")
                time.sleep(0.1)

    @property
    def running(self) -> bool:
        return self.process.poll() is None

    def close(self) -> None:
        """End the process (viewers lose the recording)."""
        end_process(self.process)
        self._log.close()


class ViewerServer(RerunProcess):
    """`rerun --serve-web` bound to `bind`: a gRPC proxy for the recording (`grpc_url`) and the web
    viewer (`viewer_url`, the page to open)."""

    def __init__(self, bind: str, memory_limit: str = "1GiB"):
        check_bind_address(bind)
        self.bind = bind
        self.grpc_port = free_port(bind)
        self.web_port = free_port(bind)
        self.grpc_url, self.viewer_url = viewer_urls(bind, self.grpc_port, self.web_port)
        super().__init__(f"rerun viewer server on {bind}",
                         ["--serve-web", "--bind", bind, "--port", str(self.grpc_port), "--web-viewer-port",
                          str(self.web_port), "--server-memory-limit", memory_limit],
                         connect_host(bind), (self.grpc_port, self.web_port))


class ViewerWindow(RerunProcess):
    """The rerun viewer (a window) listening for recordings on 127.0.0.1:`port` (`grpc_url`)."""

    def __init__(self, port: int = VIEWER_PORT, memory_limit: str = "75%"):
        self.grpc_url = f"rerun+http://127.0.0.1:{port}/proxy"
        try:
            super().__init__("rerun viewer", ["--bind", "127.0.0.1", "--port", str(port), "--memory-limit",
                                              memory_limit], "127.0.0.1", (port,))
        except DeviceError as error:
            raise DeviceError(f"{error} (--rerun spawn opens a window, which needs a display; --rerun serve "
                              "serves a web viewer instead)") from None


def running_viewer(port: int = VIEWER_PORT) -> str | None:
    """The gRPC URL of a viewer already listening on 127.0.0.1:`port` (one the user started), or None."""
    return f"rerun+http://127.0.0.1:{port}/proxy" if _listening("127.0.0.1", port) else None


__all__ = ["RerunProcess", "ViewerServer", "ViewerWindow", "connect_host", "free_port",
           "rerun_executable", "running_viewer", "viewer_urls"]
