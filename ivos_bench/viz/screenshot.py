"""The real rerun viewer, headless: open a recording (or anything ``rerun`` opens: an
``.rrd``, an index folder through the data loader) on a virtual X screen and save what
it shows as a PNG.

Needs ``Xvfb`` (Debian ``xvfb``), a Vulkan driver that works without a GPU (Debian
``mesa-vulkan-drivers``: Mesa's lavapipe; ``libgl1-mesa-dri``) and the ``rerun``
executable of rerun-sdk. :func:`unavailable_reason` says what is missing. No rerun
import: the viewer runs as its own process.
"""

from __future__ import annotations

import glob
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

#: Where Debian's Mesa installs its Vulkan driver manifests (lavapipe: ``lvp_icd.*.json``).
VULKAN_ICD_GLOBS = ("/usr/share/vulkan/icd.d/lvp_icd*.json",
                    "/usr/share/vulkan/icd.d/*.json")
DEFAULT_WINDOW = (1600, 1000)


class ScreenshotError(RuntimeError):
    """The viewer did not write a screenshot (its output is in the message)."""


def rerun_executable() -> str | None:
    """The ``rerun`` executable installed beside this Python, else the one on PATH."""
    beside = Path(sys.executable).with_name("rerun")
    if beside.is_file() and os.access(beside, os.X_OK):
        return str(beside)
    return shutil.which("rerun")


def unavailable_reason() -> str | None:
    """None when screenshots can be taken here, else what is missing (and what installs it)."""
    if sys.platform != "linux":
        return f"headless viewer screenshots are set up for Linux only (this is {sys.platform})"
    if shutil.which("Xvfb") is None:
        return "Xvfb is not installed (Debian: apt-get install xvfb)"
    if not any(glob.glob(g) for g in VULKAN_ICD_GLOBS):
        return ("no Vulkan driver manifest in /usr/share/vulkan/icd.d "
                "(Debian: apt-get install mesa-vulkan-drivers libgl1-mesa-dri)")
    if rerun_executable() is None:
        return "the rerun executable is not installed (pip install rerun-sdk)"
    return None


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _start_xvfb(width: int, height: int, timeout_s: float) -> tuple[subprocess.Popen[bytes], str]:
    """Start Xvfb on a free display (``-displayfd``); returns the process and ``:N``."""
    read_fd, write_fd = os.pipe()
    proc = subprocess.Popen(
        ["Xvfb", "-displayfd", str(write_fd), "-screen", "0", f"{width}x{height}x24",
         "-nolisten", "tcp", "-noreset"],
        pass_fds=(write_fd,), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    os.close(write_fd)
    deadline = time.monotonic() + timeout_s
    data = b""
    try:
        os.set_blocking(read_fd, False)
        while not data.endswith(b"\n"):
            if proc.poll() is not None:
                err = proc.stderr.read().decode(errors="replace") if proc.stderr else ""
                raise ScreenshotError(f"Xvfb exited with code {proc.returncode}: {err.strip()}")
            if time.monotonic() > deadline:
                proc.kill()
                raise ScreenshotError("Xvfb did not report a display in time")
            try:
                data += os.read(read_fd, 64)
            except BlockingIOError:
                time.sleep(0.02)
    finally:
        os.close(read_fd)
    return proc, ":" + data.decode().strip()


def screenshot(source: str | os.PathLike[str], out: str | os.PathLike[str], *,
               window: tuple[int, int] = DEFAULT_WINDOW, timeout_s: float = 180.0,
               path_prefix: Sequence[str | os.PathLike[str]] = (),
               env: dict[str, str] | None = None) -> Path:
    """Open ``source`` in the rerun viewer on a fresh virtual screen and write what the
    window shows to ``out`` (PNG; rerun renders it at twice the ``window`` size in
    points). ``path_prefix`` folders go first on PATH (e.g. where a ``rerun-loader-*``
    lives). Raises :class:`ScreenshotError` with the viewer's output when no file came."""
    reason = unavailable_reason()
    if reason:
        raise ScreenshotError(reason)
    exe = rerun_executable()
    assert exe is not None
    out = Path(out).resolve()
    out.unlink(missing_ok=True)
    src = os.path.abspath(source) if os.path.exists(source) else str(source)
    w, h = window
    # The pointer starts at the screen's centre: keep it off the window (drawn from the
    # top-left corner at up to 2x), so no hover tooltip covers a view.
    xvfb, display = _start_xvfb(4 * w + 64, 4 * h + 64, timeout_s=30.0)
    try:
        with tempfile.TemporaryDirectory(prefix="ivos-viewer-") as runtime:
            os.chmod(runtime, 0o700)
            run_env = dict(os.environ if env is None else env)
            run_env.update(DISPLAY=display, XDG_RUNTIME_DIR=runtime,
                           # warnings become notification toasts over the views
                           RUST_LOG="error")
            if path_prefix:
                run_env["PATH"] = os.pathsep.join(
                    [*(str(p) for p in path_prefix), run_env.get("PATH", "")])
            # Our own gRPC port: a viewer already on rerun's default port would be
            # handed the recording instead.
            cmd = [exe, src, "--port", str(_free_port()), "--screenshot-to", str(out),
                   "--window-size", f"{w}x{h}"]
            try:
                done = subprocess.run(cmd, env=run_env, capture_output=True, timeout=timeout_s,
                                      cwd=runtime, check=False)
            except subprocess.TimeoutExpired as exc:
                raise ScreenshotError(f"the viewer took more than {timeout_s:.0f} s") from exc
    finally:
        xvfb.terminate()
        try:
            xvfb.wait(timeout=10)
        except subprocess.TimeoutExpired:
            xvfb.kill()
    if done.returncode != 0 or not out.is_file():
        tail = (done.stdout + done.stderr).decode(errors="replace")[-2000:]
        raise ScreenshotError(f"rerun exited with code {done.returncode} and wrote no "
                              f"screenshot:\n{tail}")
    return out
