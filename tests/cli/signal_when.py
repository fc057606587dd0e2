"""Signal a running millsim once its files show a wanted state, without racing it.

The process is stopped (SIGSTOP) while its files are looked at, so the state that was checked
is the state the signal finds: polling a running process raced with its end on a fast machine
(CI). Used by the CLI tests as `from signal_when import signal_when`.
"""
import os, signal, sys, time


def finished(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] in "ZX"
    except FileNotFoundError:
        return True


def signal_when(pid, ready, sig, what, timeout_s=300):
    """Send `sig` to `pid` once `ready()` holds; exit with a message naming `what` if it never does."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        time.sleep(0.01)
        if finished(pid):
            sys.exit(f"the process ended before {what}")
        os.kill(pid, signal.SIGSTOP)
        try:
            ok = ready()
        except OSError:  # a file being replaced: look again
            ok = False
        if ok:
            os.kill(pid, sig)  # a catchable signal is delivered when the process continues
        try:
            os.kill(pid, signal.SIGCONT)
        except ProcessLookupError:
            pass
        if ok:
            return
    os.kill(pid, signal.SIGKILL)
    sys.exit(f"no {what} within {timeout_s} s")
