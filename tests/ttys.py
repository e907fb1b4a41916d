"""Running ``simplugin`` with its stderr on a real terminal (a pty), as a person would."""

from __future__ import annotations

import os
import subprocess
import sys
import threading


def run_with_tty_stderr(argv: list[str], timeout: float = 90) -> tuple[int, str, str]:
    """(exit code, stdout, what reached the terminal on stderr) of ``simplugin argv``."""
    master, slave = os.openpty()
    got: list[bytes] = []

    def drain():
        while True:
            try:
                data = os.read(master, 4096)
            except OSError:  # EIO: the last writer closed the terminal
                return
            if not data:
                return
            got.append(data)

    reader = threading.Thread(target=drain, daemon=True)
    reader.start()
    env = dict(os.environ, COLUMNS="100")
    proc = subprocess.Popen(
        [sys.executable, "-m", "simplugin", *argv], stdout=subprocess.PIPE, stderr=slave, env=env
    )
    os.close(slave)
    out, _ = proc.communicate(timeout=timeout)
    reader.join(10)
    os.close(master)
    return proc.returncode, out.decode(), b"".join(got).decode(errors="replace")
