"""Start a demlab process, wait until it is ready, send it Ctrl-C (SIGINT), collect what it says."""
import os
import signal
import subprocess
import sys
import time


def interrupt_when_ready(args, ready, timeout=240.0):
    """Run `python args...` with this tree importable; once ready(proc) is true (polled), send
    SIGINT. Returns (return code, stdout, stderr). ready may read proc.stdout itself."""
    env = dict(os.environ, PYTHONPATH=os.getcwd() + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen([sys.executable, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        deadline = time.monotonic() + timeout
        while not ready(proc):
            if proc.poll() is not None or time.monotonic() > deadline:
                out, err = proc.communicate(timeout=10) if proc.poll() is not None else ("", "")
                raise AssertionError(f"the process ended or hung before it was ready: {out} {err}")
            time.sleep(0.1)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=timeout)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return proc.returncode, out, err
