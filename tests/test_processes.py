"""Every process the project starts ends with the process that started it: the rerun server (alone
and under a served session), a sweep's workers, the emulator; on SIGINT, SIGTERM, SIGHUP and the
parent's SIGKILL. Real process trees and real signals; only loopback addresses are listened on."""

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from commands import refuse_viewer_servers, run_here
from processes import started, tree, wait_for_tree, wait_until_ended

ROOT = Path(__file__).resolve().parents[1]
ENV = dict(os.environ, MUJOCO_GL="egl", PYTHONPATH=str(ROOT))
STOP_SIGNALS = ["SIGINT", "SIGTERM", "SIGHUP", "SIGKILL"]

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads process trees from /proc")


PYTHONS_SIGINT = "import signal; signal.signal(signal.SIGINT, signal.default_int_handler);"
"""A parent that leaves SIGINT to Python (KeyboardInterrupt) even where the tests were started as
a background job, which starts its programs with SIGINT ignored."""


def python(code: str) -> list[str]:
    return [sys.executable, "-c", code]


def read_until(stream, text: str) -> list[str]:
    """The lines of `stream` up to the first that holds `text` (all of them if it never comes)."""
    lines = []
    for line in stream:
        lines.append(line)
        if text in line:
            break
    return lines


@pytest.mark.parametrize("name", STOP_SIGNALS)
def test_a_child_process_dies_with_its_parent(name):
    """Not one of these signals is handled by the parent: only the kernel ends the child."""
    code = (f"{PYTHONS_SIGINT} from dcoach.processes import child_process; "
            "child = child_process(['sleep', '600']); print(child.pid, flush=True); signal.pause()")
    with started(python(code), cwd=ROOT, env=ENV, stdout=subprocess.PIPE, text=True) as (parent, seen):
        child = int(parent.stdout.readline())
        seen |= tree(parent.pid)
        assert {pid for pid, _ in seen} == {child}
        parent.send_signal(signal.Signals[name])
        parent.wait(timeout=60)
        assert not wait_until_ended(seen), f"the child outlived its parent's {name}"


@pytest.mark.parametrize("name", STOP_SIGNALS)
def test_the_rerun_server_dies_with_its_parent(name):
    """The server is the rerun program itself, a child of the parent (no wrapper in between to
    leave it orphaned), and it is gone when the parent is, whatever ended the parent."""
    code = (f"{PYTHONS_SIGINT} from dcoach.viz.server import ViewerServer; server = ViewerServer('127.0.0.1'); "
            "print(server.process.pid, server.grpc_port, flush=True); signal.pause()")
    with started(python(code), cwd=ROOT, env=ENV, stdout=subprocess.PIPE, text=True) as (parent, seen):
        server_pid, port = map(int, parent.stdout.readline().split())
        seen |= tree(parent.pid)
        assert {pid for pid, _ in seen} == {server_pid}
        assert Path(f"/proc/{server_pid}/exe").resolve().name == "rerun"
        parent.send_signal(signal.Signals[name])
        parent.wait(timeout=60)
        assert not wait_until_ended(seen), f"the rerun server outlived its parent's {name}"


def serve(minutes: float, *options: str) -> list[str]:
    return [sys.executable, "-m", "tasks.reacher", "--teacher", "sim", "--minutes", str(minutes), "--torch-threads",
            "1", "--rerun", "serve", *options]


def ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # as a shell starts a job in the background


@pytest.mark.parametrize("name, to_group, sigint_ignored", [
    ("SIGINT", False, True),  # to the session's pid alone, started as a background job
    ("SIGINT", True, False),  # Ctrl-C in its terminal: the whole process group
    ("SIGTERM", False, False),
    ("SIGHUP", False, False),
    ("SIGKILL", False, False),
])
def test_a_signal_ends_a_served_sessions_wait_and_its_server(name, to_group, sigint_ignored):
    """The session is over and keeps serving; the signal ends it and the server with it, with no
    transport error from the recording's connection."""
    with started(serve(0.05, "--quiet"), cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                 text=True, start_new_session=True, preexec_fn=ignore_sigint if sigint_ignored else None) \
            as (session, seen):
        lines = read_until(session.stdout, "still serving the recording")
        assert "still serving the recording" in lines[-1], lines
        seen |= tree(session.pid)
        assert seen, "the session started no server"
        number = signal.Signals[name]
        os.killpg(session.pid, number) if to_group else session.send_signal(number)
        _, stderr = session.communicate(timeout=60)
        assert session.returncode == (-signal.SIGKILL if name == "SIGKILL" else 0), stderr
        assert not wait_until_ended(seen), f"the rerun server outlived the session's {name}"
        assert "ERROR" not in stderr and "transport error" not in stderr, stderr


def test_sigterm_while_teaching_stops_the_session_and_its_server_without_waiting(tmp_path):
    """SIGTERM asks the process to end: the session writes what it did and exits 143, serving no longer."""
    with started(serve(5, "--progress-seconds", "1", "--out", str(tmp_path / "out")), cwd=ROOT, env=ENV,
                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) as (session, seen):
        lines = read_until(session.stdout, "realtime")  # a progress line: the session's loop runs
        assert "realtime" in lines[-1], lines
        seen |= tree(session.pid)
        session.send_signal(signal.SIGTERM)
        stdout, stderr = session.communicate(timeout=120)
        assert session.returncode == 143, stderr
        assert "stopped (SIGTERM)" in stderr and "still serving" not in stdout
        assert (tmp_path / "out" / "summary.json").exists()
        assert not wait_until_ended(seen), "the rerun server outlived the session"


def test_a_sweeps_workers_die_with_a_killed_sweep(tmp_path):
    """SIGKILL: no handler of the sweep runs; its workers, each in a session of minutes, end anyway."""
    args = [sys.executable, "-m", "tasks.sweep", "--task", "reacher", "--variants", "A", "--sessions", "2",
            "--minutes", "10", "--grid", "error-magnitude=0.2", "--workers", "2", "--out", str(tmp_path / "sweep")]
    with started(args, cwd=ROOT, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True) \
            as (sweep, seen):
        workers = wait_for_tree(sweep.pid, 2, match="spawn_main")
        seen |= workers | tree(sweep.pid)
        assert len(workers) >= 2, f"the sweep's workers did not start: {sweep.stderr.read() if sweep.poll() else ''}"
        sweep.kill()
        sweep.wait(timeout=60)
        assert not wait_until_ended(seen), "a worker (or the resource tracker) outlived the sweep"


@pytest.mark.parametrize("name", ["SIGHUP", "SIGKILL"])
def test_an_executors_workers_die_with_their_parent(name):
    """Signals the executor does not handle (it kills its workers itself on SIGINT and SIGTERM)."""
    code = ("import time; from dcoach.evaluation.executor import LocalExecutor; "
            "LocalExecutor(2, progress=False).run(time.sleep, [600, 600])")
    with started(python(code), cwd=ROOT, env=ENV) as (parent, seen):
        workers = wait_for_tree(parent.pid, 2, match="spawn_main")
        seen |= workers | tree(parent.pid)
        assert len(workers) >= 2, "the workers did not start"
        parent.send_signal(signal.Signals[name])
        parent.wait(timeout=60)
        assert not wait_until_ended(seen), f"a worker outlived its parent's {name}"


def test_sighup_stops_the_emulator():
    """The terminal it ran in closed: it stops as on Ctrl-C, saying what it served."""
    with started([sys.executable, "-m", "tasks.emulate"], cwd=ROOT, env=ENV, stdout=subprocess.PIPE,
                 stderr=subprocess.PIPE, text=True) as (emulator, _):
        lines = read_until(emulator.stdout, "Ctrl-C stops it")
        assert "Ctrl-C stops it" in lines[-1], lines
        emulator.send_signal(signal.SIGHUP)
        _, stderr = emulator.communicate(timeout=60)
        assert emulator.returncode == 0 and "packets answered" in stderr, stderr


def test_wildcard_and_machine_addresses_are_accepted_and_urls_name_loopback():
    import urllib.parse
    from dcoach.viz.server import viewer_urls
    from dcoach.viz.target import parse_rerun_target
    for address in ("127.0.0.1", "127.0.0.2", "::1", "0.0.0.0", "::"):  # 127.0.0.0/8 is all this machine's
        assert parse_rerun_target("serve", address).bind == address
    grpc, page = viewer_urls("0.0.0.0", 1234, 5678)
    assert grpc == "rerun+http://127.0.0.1:1234/proxy"
    assert page == "http://127.0.0.1:5678/?url=rerun%2Bhttp://127.0.0.1:1234/proxy&renderer=webgl"
    grpc, page = viewer_urls("::", 1234, 5678)
    assert grpc == "rerun+http://[::1]:1234/proxy"
    assert urllib.parse.unquote(page) == "http://[::1]:5678/?url=rerun+http://[::1]:1234/proxy&renderer=webgl"


def test_an_ipv6_loopback_server_answers_at_its_url():
    import urllib.request
    from dcoach.viz.server import ViewerServer
    server = ViewerServer("::1")
    try:
        with urllib.request.urlopen(server.viewer_url, timeout=30) as page:
            assert page.status == 200
    finally:
        server.close()
    assert server.process.poll() is not None


def test_an_address_not_of_this_machine_is_refused_in_one_line(capsys, monkeypatch):
    refuse_viewer_servers(monkeypatch)
    address = "198.51.100.7"  # TEST-NET-2: documentation only, never a machine's
    result = run_here(capsys, "tasks.reacher", serve(0.05, "--rerun-bind", address)[3:])  # refused while read
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 2 and "Traceback" not in result.stderr, result.stderr  # the usage line and the error
    assert f"--rerun-bind {address} is not an address of this machine" in lines[1]
    assert "0.0.0.0 or ::" in lines[1]
