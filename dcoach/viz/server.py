"""A rerun web viewer served from this machine, listening on one chosen address (loopback by default).

rerun's Python SDK serves its gRPC and web-viewer servers on every network interface and takes no
address; the rerun CLI takes `--bind`. So a served session runs `python -m rerun --serve-web --bind
ADDRESS` in a child process and connects its recording to that server, which keeps the data for
viewers that connect late.
"""

from __future__ import annotations

import ipaddress
import socket
import subprocess
import sys
import tempfile
import time
from urllib.parse import quote

from dcoach.errors import DeviceError

STARTUP_SECONDS = 30.0
"""How long the server may take to start listening [s]."""


def free_port(address: str) -> int:
    """A TCP port that is free on `address` now."""
    family = socket.AF_INET6 if ipaddress.ip_address(address).version == 6 else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        probe.bind((address, 0))
        return probe.getsockname()[1]


def _host(address: str) -> str:
    """The host to connect to for a server bound to `address` (an unspecified address: loopback)."""
    ip = ipaddress.ip_address(address)
    if ip.is_unspecified:
        return "::1" if ip.version == 6 else "127.0.0.1"
    return address


def _url_host(host: str) -> str:
    return f"[{host}]" if ipaddress.ip_address(host).version == 6 else host


class ViewerServer:
    """`rerun --serve-web` bound to `bind`: a gRPC proxy for the recording and the web viewer.

    `grpc_url` is what a recording connects to; `viewer_url` is the page to open (WebGL renderer,
    which works on machines without a GPU, where the default WebGPU renderer may not)."""

    def __init__(self, bind: str, memory_limit: str = "1GiB"):
        self.bind = bind
        self.grpc_port = free_port(bind)
        self.web_port = free_port(bind)
        host = _url_host(_host(bind))
        self.grpc_url = f"rerun+http://{host}:{self.grpc_port}/proxy"
        viewer_host = host if not ipaddress.ip_address(bind).is_unspecified else _url_host(socket.gethostname())
        self.viewer_url = (f"http://{viewer_host}:{self.web_port}/?url="
                           f"{quote(f'rerun+http://{viewer_host}:{self.grpc_port}/proxy', safe=':/')}&renderer=webgl")
        self._log = tempfile.TemporaryFile()  # a file, not a pipe: a full pipe would stall the server
        self.process = subprocess.Popen(
            [sys.executable, "-m", "rerun", "--serve-web", "--bind", bind, "--port", str(self.grpc_port),
             "--web-viewer-port", str(self.web_port), "--server-memory-limit", memory_limit],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=self._log)
        try:
            self._wait_until_listening()
        except BaseException:
            self.close()
            raise

    def _wait_until_listening(self) -> None:
        deadline = time.monotonic() + STARTUP_SECONDS
        for port in (self.grpc_port, self.web_port):
            while True:
                if self.process.poll() is not None:
                    self._log.seek(0)
                    error = self._log.read().decode(errors="replace").strip()
                    raise DeviceError(f"the rerun viewer server could not start on {self.bind}: "
                                      f"{error.splitlines()[-1] if error else 'it exited'}")
                try:
                    with socket.create_connection((_host(self.bind), port), timeout=1.0):
                        break
                except OSError:
                    if time.monotonic() > deadline:
                        raise DeviceError(f"the rerun viewer server did not listen on {self.bind}:{port} within "
                                          f"{STARTUP_SECONDS:g} s") from None
                    time.sleep(0.1)

    def close(self) -> None:
        """Stop the server (viewers lose the recording)."""
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self._log.close()


__all__ = ["ViewerServer", "free_port"]
